#include <QLabel>
#include <QMessageBox>
#include <QTemporaryDir>
#include <QTextStream>
#include <QtTest>
#include <cmath>

#include "planner/so3.hpp"
#include "widgets/testbed/camera_view_dock.hpp"

using cubeplan::widgets::CameraViewDock;
namespace tb = cubeplan::testbed;

class TestCameraViewDock : public QObject {
  Q_OBJECT

 private slots:
  // The renderer source: the dock shows the first vehicle's pose within the acceptance
  // limits at 1 m, doubled for one frame (1 mm across, 8 mm in depth, 1°), of the
  // renderer's truth, with its 1σ; the vehicle out of view says "no pose: …"; the scene
  // pose is the placement times the camera pose (default: 1 m above the origin, looking
  // down: camera (x, y, z) is scene (x, −y, 1 − z)).
  void rendererPoseMatchesTheTruth() {
    CameraViewDock dock;
    dock.resize(900, 800);
    dock.show();
    dock.setFrameInterval(0.005);
    dock.openRenderer(3);
    QTRY_VERIFY_WITH_TIMEOUT(dock.shownSnapshot() && dock.shownSnapshot()->frames >= 15 &&
                                 dock.shownSnapshot()->vehicles.size() == 2 &&
                                 dock.shownSnapshot()->vehicles[0].estimate.found(),
                             60000);
    dock.setPlaying(false);
    const auto s = dock.shownSnapshot();
    const tb::CameraViewVehicle& v = s->vehicles[0];
    QVERIFY(v.truth);
    const Eigen::Vector3d e = v.estimate.t - v.truth->t;
    QVERIFY2(std::hypot(e.x(), e.y()) < 1e-3, qPrintable(QString::number(e.norm())));
    QVERIFY(std::abs(e.z()) < 8e-3);
    QVERIFY(cubeplan::planner::so3::log(v.estimate.R * v.truth->R.transpose()).norm() <
            1.0 * M_PI / 180);
    const QString text = dock.poseText();
    QVERIFY2(text.contains("chaser (tracked)") || text.contains("chaser (cold start)"),
             qPrintable(text));
    QVERIFY(text.contains("±"));
    QVERIFY(text.contains("roll"));
    QVERIFY(text.contains("target: no pose: "));
    const auto scene = dock.sceneVehicles();
    QCOMPARE(scene.size(), std::size_t{1});
    const Eigen::Vector3d t = v.estimate.t;
    QVERIFY((scene[0].pose.translation() - Eigen::Vector3d(t.x(), -t.y(), 1.0 - t.z())).norm() <
            1e-9);
    QCOMPARE(scene[0].leds.size(), std::size_t{8});
  }

  // A bad camera file gives the error dialog naming it and keeps the previous camera and
  // the vehicle on show; a good one is then taken.
  void badCameraFileKeepsThePreviousState() {
    QTemporaryDir dir;
    QFile bad(dir.filePath("bad.yml"));
    QVERIFY(bad.open(QIODevice::WriteOnly));
    QTextStream(&bad) << "%YAML:1.0\nimage_width: 640\n";
    bad.close();
    CameraViewDock dock;
    dock.show();
    dock.setFrameInterval(0.005);
    dock.openRenderer(5);
    QTRY_VERIFY_WITH_TIMEOUT(dock.shownSnapshot() && dock.shownSnapshot()->frames >= 3, 60000);
    dock.setPlaying(false);
    const auto before = dock.shownSnapshot()->frames;
    dock.loadCamera(dir.filePath("bad.yml"));
    QTRY_VERIFY_WITH_TIMEOUT(dock.findChild<QMessageBox*>("errorMessage"), 60000);
    auto* box = dock.findChild<QMessageBox*>("errorMessage");
    QVERIFY2(box->text().contains("bad.yml"), qPrintable(box->text()));
    box->close();
    const auto s = dock.shownSnapshot();
    QCOMPARE(QString::fromStdString(s->cameraLabel), QString("trial camera (built in)"));
    QCOMPARE(s->source, tb::CameraViewSource::Renderer);
    QVERIFY(s->frames >= before);
    QVERIFY(s->image);
    QVERIFY(s->vehicles[0].estimate.found());
    QVERIFY(dock.findChild<QLabel*>("cameraViewCameraLabel")->text().contains("trial camera"));
    const QString good = QStringLiteral(CUBEPLAN_TEST_DATA) + "/vpe/camera.yml";
    dock.loadCamera(good);
    QTRY_VERIFY_WITH_TIMEOUT(QString::fromStdString(dock.shownSnapshot()->cameraLabel) == good,
                             60000);
  }
};

QTEST_MAIN(TestCameraViewDock)
#include "test_camera_view_dock.moc"
