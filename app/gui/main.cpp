// cubeplan: the desktop application (and, without a display, the headless planner).
#include <QApplication>
#include <QFileInfo>
#include <QIcon>
#include <QMessageBox>
#include <QSurfaceFormat>
#include <QTimer>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "app/error_report.hpp"
#include "app/gui/main_window.hpp"
#include "app/plan_command.hpp"
#include "planner/errors.hpp"
#include "scene/atomic_file.hpp"
#include "scene/mesh.hpp"
#include "scene/mesh_repository.hpp"
#include "scene/scenario.hpp"
#include "widgets/view/scene_view.hpp"

namespace {

using namespace cubeplan::app;

const char* kUsage = R"(usage: cubeplan [SCENARIO]
       cubeplan --headless SCENARIO --out DIR [--samples N] [--iterations N] [--seed S]
                [--threads N]

Opens the CubePlan window, with SCENARIO (a scenario file, or the name of a built-in
scenario such as reconfiguration-acsz) when given.

  --headless SCENARIO  plan without a window, exactly as `cubeplan-cli plan` does: one
                       line per iteration, then DIR/plan.json, DIR/trajectory.csv and
                       DIR/commands.csv (10 Hz), written atomically
  --out DIR            the output directory of --headless
  --samples N, --iterations N, --seed S, --threads N
                       override the scenario's planner settings (--headless only)
  --help               show this help
  --version            show the version

Without a display (DISPLAY, WAYLAND_DISPLAY and QT_QPA_PLATFORM all unset) and without
--headless, SCENARIO (default reconfiguration-acsz) is planned headless into --out DIR
(default out/<scenario name>) and the report's location is printed.

Exit codes (headless): 0 planned; 2 bad command line; 3 invalid input (scenario, mesh,
start or goal inside an obstacle); 5 no feasible plan; 6 cancelled (Ctrl-C).
)";

struct Options {
  std::optional<std::string> scenario;  // positional
  std::optional<std::string> headless;
  std::optional<std::string> out;
  PlanOptions plan;
  bool help = false;
  bool version = false;
};

bool parseInteger(const std::string& text, double max, double& value) {
  char* end = nullptr;
  value = std::strtod(text.c_str(), &end);
  return end != text.c_str() && *end == '\0' && value >= 0 && value <= max &&
         value == static_cast<double>(static_cast<long long>(value));
}

// Parses the arguments; false (after printing the problem) for a bad command line.
// `allowUnknown`: options Qt understands (e.g. -platform) are left for QApplication.
bool parse(const std::vector<std::string>& args, Options& o, bool allowUnknown) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&](std::string& out) {
      if (i + 1 >= args.size()) {
        std::fprintf(stderr, "cubeplan: %s needs a value (see --help)\n", a.c_str());
        return false;
      }
      out = args[++i];
      return true;
    };
    auto number = [&](double max, double& out) {
      std::string text;
      if (!value(text)) {
        return false;
      }
      if (!parseInteger(text, max, out)) {
        std::fprintf(stderr, "cubeplan: %s: expected a non-negative integer, got '%s'\n", a.c_str(),
                     text.c_str());
        return false;
      }
      return true;
    };
    std::string text;
    double n = 0;
    if (a == "--help" || a == "-h") {
      o.help = true;
    } else if (a == "--version") {
      o.version = true;
    } else if (a == "--headless") {
      if (!value(text)) {
        return false;
      }
      o.headless = text;
    } else if (a == "--out") {
      if (!value(text)) {
        return false;
      }
      o.out = text;
    } else if (a == "--samples") {
      if (!number(1e9, n)) {
        return false;
      }
      o.plan.samples = static_cast<int>(n);
    } else if (a == "--iterations") {
      if (!number(1e9, n)) {
        return false;
      }
      o.plan.iterations = static_cast<int>(n);
    } else if (a == "--threads") {
      if (!number(1024, n)) {
        return false;
      }
      o.plan.threads = static_cast<int>(n);
    } else if (a == "--seed") {
      if (!number(9.007199254740992e15, n)) {
        return false;
      }
      o.plan.seed = static_cast<std::uint64_t>(n);
    } else if (!a.empty() && a[0] == '-') {
      if (!allowUnknown) {
        std::fprintf(stderr, "cubeplan: unknown option '%s' (see --help)\n", a.c_str());
        return false;
      }
    } else if (!o.scenario) {
      o.scenario = a;
    } else if (!allowUnknown) {
      std::fprintf(stderr, "cubeplan: more than one scenario given ('%s', '%s')\n",
                   o.scenario->c_str(), a.c_str());
      return false;
    }
  }
  return true;
}

// Runs the command line's plan code path, with its messages and exit codes.
int planHeadless(const PlanOptions& options) {
  try {
    return runPlan(options);
  } catch (const cubeplan::Error& e) {
    return cubeplan::app::reportError("cubeplan", e);
  }
}

bool hasDisplay() {
  for (const char* v : {"DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM"}) {
    const char* value = std::getenv(v);
    if (value != nullptr && *value != '\0') {
      return true;
    }
  }
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  Options o;
  const bool gui = hasDisplay();
  // With a window, unknown options may be Qt's (-platform, -style): QApplication takes
  // those and the rest is checked below. Headless, every option must be ours.
  if (!parse(args, o, /*allowUnknown=*/true)) {
    return kExitUsage;
  }
  if ((o.headless || !gui) && !o.help && !o.version) {
    o = Options{};
    if (!parse(args, o, /*allowUnknown=*/false)) {
      return kExitUsage;
    }
  }
  if (o.help) {
    std::fputs(kUsage, stdout);
    return kExitOk;
  }
  if (o.version) {
    std::printf("cubeplan %s\n", CUBEPLAN_VERSION);
    return kExitOk;
  }

  if (o.headless) {
    if (!o.out) {
      std::fprintf(stderr, "cubeplan: --headless needs --out DIR (see --help)\n");
      return kExitUsage;
    }
    if (o.scenario) {
      std::fprintf(stderr, "cubeplan: give the scenario once, after --headless\n");
      return kExitUsage;
    }
    PlanOptions p = o.plan;
    p.scenario = *o.headless;
    p.outDir = *o.out;
    return planHeadless(p);
  }

  if (!gui) {
    PlanOptions p = o.plan;
    p.scenario = o.scenario.value_or("reconfiguration-acsz");
    p.outDir = o.out.value_or(
        (std::filesystem::path("out") / std::filesystem::path(p.scenario).stem()).string());
    std::printf(
        "cubeplan: no display (DISPLAY, WAYLAND_DISPLAY and QT_QPA_PLATFORM are unset): "
        "planning %s headless\n",
        p.scenario.c_str());
    std::fflush(stdout);
    const int code = planHeadless(p);
    const std::filesystem::path report = std::filesystem::absolute(p.outDir) / "plan.json";
    if (std::filesystem::exists(report)) {
      std::printf("report: %s (trajectory.csv and commands.csv beside it)\n",
                  report.string().c_str());
    }
    return code;
  }
  if (o.out || o.plan.samples || o.plan.iterations || o.plan.seed || o.plan.threads) {
    std::fprintf(stderr,
                 "cubeplan: --out, --samples, --iterations, --seed and --threads "
                 "need --headless (see --help)\n");
    return kExitUsage;
  }

  QSurfaceFormat::setDefaultFormat(cubeplan::widgets::SceneView::defaultFormat());
  QApplication app(argc, argv);
  QApplication::setOrganizationName("CubePlan");
  QApplication::setApplicationName("CubePlan");
  QApplication::setApplicationVersion(CUBEPLAN_VERSION);
  Q_INIT_RESOURCE(cubeplan);
  QApplication::setWindowIcon(QIcon(":/icons/cubeplan.svg"));

  // What is left after Qt took its own options (-platform, -style, …).
  Options remaining;
  std::vector<std::string> left;
  for (const QString& a : app.arguments().mid(1)) {
    left.push_back(a.toStdString());
  }
  if (!parse(left, remaining, false)) {
    return kExitUsage;
  }

  // Mesh files are imported by cubeplan-mesh-import, a program of their own next to this
  // one: a file that crashes or hangs the importer ends that process, not the window and
  // the user's scene (scene::importMeshInChildProcess).
  const std::string worker =
      (std::filesystem::path(QCoreApplication::applicationDirPath().toStdString()) /
       "cubeplan-mesh-import")
          .string();
  if (!cubeplan::scene::useMeshImportWorker(cubeplan::scene::MeshRepository::global(), worker)) {
    std::fprintf(stderr,
                 "cubeplan: %s is missing; meshes are imported in this process (a bad mesh "
                 "file can then crash the application)\n",
                 worker.c_str());
  }

  cubeplan::app::MainWindow window;
  window.show();
  const std::optional<std::string> scenario = remaining.scenario;
  QTimer::singleShot(0, &window, [&window, scenario] {
    if (scenario) {
      const QString s = QString::fromStdString(*scenario);
      if (QFileInfo::exists(s)) {
        window.openFile(s);
      } else {
        window.openExample(s);  // a built-in name, or a message naming the choices
      }
    } else if (!window.offerRestore()) {
      window.openExample("reconfiguration-acsz");
    }
  });
  return app.exec();
}
