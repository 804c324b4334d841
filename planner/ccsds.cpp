#include "planner/ccsds.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>

#include "planner/errors.hpp"
#include "planner/so3.hpp"

namespace cubeplan::planner {

namespace {

constexpr double kMetresPerKm = 1000.0;
constexpr double kDegPerRad = 180.0 / std::numbers::pi;
constexpr std::size_t kMaxLine = 254;  // ODM/ADM: lines of at most 254 ASCII characters

// ---- time tags -------------------------------------------------------------------------

// A UTC time tag as whole days since 1970-01-01 and seconds into the day.
struct TimeTag {
  std::int64_t days = 0;
  double seconds = 0.0;
};

// Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's algorithm).
std::int64_t daysFromCivil(std::int64_t y, int m, int d) {
  y -= m <= 2 ? 1 : 0;
  const std::int64_t era = (y >= 0 ? y : y - 399) / 400;
  const std::int64_t yoe = y - era * 400;
  const std::int64_t doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const std::int64_t doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + doe - 719468;
}

void civilFromDays(std::int64_t z, std::int64_t& y, int& m, int& d) {
  z += 719468;
  const std::int64_t era = (z >= 0 ? z : z - 146096) / 146097;
  const std::int64_t doe = z - era * 146097;
  const std::int64_t yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const std::int64_t doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const std::int64_t mp = (5 * doy + 2) / 153;
  d = static_cast<int>(doy - (153 * mp + 2) / 5 + 1);
  m = static_cast<int>(mp < 10 ? mp + 3 : mp - 9);
  y = yoe + era * 400 + (m <= 2 ? 1 : 0);
}

bool leapYear(std::int64_t y) {
  return (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
}

int daysInMonth(std::int64_t y, int m) {
  static const int kDays[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  return m == 2 && leapYear(y) ? 29 : kDays[m - 1];
}

// Reads `n` decimal digits at s[i], advancing i; false when they are not all digits.
bool digits(const std::string& s, std::size_t& i, int n, int& out) {
  if (i + static_cast<std::size_t>(n) > s.size()) {
    return false;
  }
  out = 0;
  for (int k = 0; k < n; ++k, ++i) {
    if (s[i] < '0' || s[i] > '9') {
      return false;
    }
    out = out * 10 + (s[i] - '0');
  }
  return true;
}

// Parses YYYY-MM-DDThh:mm:ss[.d…][Z] or YYYY-DDDThh:mm:ss[.d…][Z] (CCSDS ASCII time codes
// A and B); nullopt when malformed.
std::optional<TimeTag> parseTimeTag(const std::string& s) {
  std::size_t i = 0;
  int year = 0, month = 0, day = 0, hour = 0, minute = 0, second = 0;
  if (!digits(s, i, 4, year) || i >= s.size() || s[i++] != '-') {
    return std::nullopt;
  }
  std::int64_t days = 0;
  const std::size_t dash = s.find('-', i);
  const std::size_t tee = s.find('T', i);
  if (tee == std::string::npos) {
    return std::nullopt;
  }
  if (dash != std::string::npos && dash < tee) {  // calendar date
    if (!digits(s, i, 2, month) || s[i++] != '-' || !digits(s, i, 2, day)) {
      return std::nullopt;
    }
    if (month < 1 || month > 12 || day < 1 || day > daysInMonth(year, month)) {
      return std::nullopt;
    }
    days = daysFromCivil(year, month, day);
  } else {  // day of year
    int doy = 0;
    if (!digits(s, i, 3, doy) || doy < 1 || doy > (leapYear(year) ? 366 : 365)) {
      return std::nullopt;
    }
    days = daysFromCivil(year, 1, 1) + doy - 1;
  }
  if (i >= s.size() || s[i++] != 'T' || !digits(s, i, 2, hour) || i >= s.size() || s[i++] != ':' ||
      !digits(s, i, 2, minute) || i >= s.size() || s[i++] != ':' || !digits(s, i, 2, second)) {
    return std::nullopt;
  }
  // Second 60 is a leap second (UTC).
  if (hour > 23 || minute > 59 || second > 60) {
    return std::nullopt;
  }
  double fraction = 0.0;
  if (i < s.size() && s[i] == '.') {
    ++i;
    double scale = 0.1;
    const std::size_t first = i;
    while (i < s.size() && s[i] >= '0' && s[i] <= '9') {
      fraction += scale * (s[i] - '0');
      scale *= 0.1;
      ++i;
    }
    if (i == first) {
      return std::nullopt;
    }
  }
  if (i < s.size() && s[i] == 'Z') {
    ++i;
  }
  if (i != s.size()) {
    return std::nullopt;
  }
  return TimeTag{days, hour * 3600.0 + minute * 60.0 + second + fraction};
}

TimeTag requireTimeTag(const std::string& s, const std::string& field) {
  const std::optional<TimeTag> tag = parseTimeTag(s);
  if (!tag) {
    throw InvalidInput(field, "'" + s +
                                  "' is not a CCSDS UTC time tag (YYYY-MM-DDThh:mm:ss[.f] or "
                                  "YYYY-DDDThh:mm:ss[.f])");
  }
  return *tag;
}

double secondsBetween(const TimeTag& a, const TimeTag& b) {
  return static_cast<double>(b.days - a.days) * 86400.0 + (b.seconds - a.seconds);
}

// Microseconds of epoch + t from the start of the epoch's day.
std::int64_t microsOfDay(const TimeTag& epoch, double t) {
  return std::llround((epoch.seconds + t) * 1e6);
}

// YYYY-MM-DDThh:mm:ss.ffffff of the day `days` plus `micros` (any sign, carried into days).
std::string formatTimeTag(std::int64_t days, std::int64_t micros) {
  constexpr std::int64_t kDay = 86400LL * 1000000LL;
  std::int64_t carry = micros / kDay;
  micros %= kDay;
  if (micros < 0) {
    micros += kDay;
    --carry;
  }
  std::int64_t y = 0;
  int m = 0, d = 0;
  civilFromDays(days + carry, y, m, d);
  const std::int64_t secs = micros / 1000000;
  const std::int64_t frac = micros % 1000000;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04lld-%02d-%02dT%02lld:%02lld:%02lld.%06lld",
                static_cast<long long>(y), m, d, static_cast<long long>(secs / 3600),
                static_cast<long long>((secs / 60) % 60), static_cast<long long>(secs % 60),
                static_cast<long long>(frac));
  return buf;
}

// ---- writing ---------------------------------------------------------------------------

void requireText(const std::string& value, const std::string& field, bool allowEmpty = false) {
  if (!allowEmpty && value.empty()) {
    throw InvalidInput(field, "must not be empty");
  }
  for (const char c : value) {
    if (c < 0x20 || c > 0x7e) {
      throw InvalidInput(field, "must be printable ASCII on one line (CCSDS KVN)");
    }
  }
  if (!value.empty() && (value.front() == ' ' || value.back() == ' ')) {
    throw InvalidInput(field, "must not start or end with a space");
  }
  if (value.size() > 200) {
    throw InvalidInput(field, "is longer than 200 characters");
  }
}

void appendKey(std::string& out, const char* key, const std::string& value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%-20s = ", key);
  out += buf;
  out += value;
  out += '\n';
}

void appendComment(std::string& out, const std::string& text) {
  out += text.empty() ? "COMMENT\n" : "COMMENT " + text + "\n";
}

void appendNumber(std::string& out, double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, " %.15e", v);
  out += buf;
}

// Checks the samples and returns their time tags (µs resolution, strictly increasing).
std::vector<std::string> timeTags(const std::vector<double>& t, const std::vector<State>& states,
                                  const TimeTag& epoch) {
  if (t.empty()) {
    throw InvalidInput("t", "needs at least one sample");
  }
  if (t.size() != states.size()) {
    throw InvalidInput("states", "has " + std::to_string(states.size()) + " entries for " +
                                     std::to_string(t.size()) + " times");
  }
  std::vector<std::string> tags;
  tags.reserve(t.size());
  std::int64_t previous = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    const std::string field = "t[" + std::to_string(k) + "]";
    requireFinite(t[k], field);
    if (std::abs(t[k]) > 1e9) {
      throw InvalidInput(field, "is more than 1e9 s from the epoch");
    }
    const std::int64_t micros = microsOfDay(epoch, t[k]);
    if (k > 0 && micros <= previous) {
      throw InvalidInput(field, "must be later than t[" + std::to_string(k - 1) +
                                    "] by at least 1 microsecond (the time tag resolution)");
    }
    previous = micros;
    const State& s = states[k];
    const std::string sf = "states[" + std::to_string(k) + "]";
    if (!s.x.allFinite() || !s.v.allFinite() || !s.w.allFinite() || !s.R.allFinite()) {
      throw InvalidInput(sf, "must be finite");
    }
    if (!so3::isRotation(s.R)) {
      throw InvalidInput(sf + ".R", "must be a rotation matrix");
    }
    tags.push_back(formatTimeTag(epoch.days, micros));
  }
  return tags;
}

struct Prepared {
  TimeTag epoch;
  std::vector<std::string> tags;
};

Prepared prepare(const std::vector<double>& t, const std::vector<State>& states,
                 const CcsdsMetadata& m) {
  requireText(m.objectName, "ccsds.objectName");
  requireText(m.objectId, "ccsds.objectId");
  requireText(m.originator, "ccsds.originator");
  requireText(m.centerName, "ccsds.centerName");
  if (m.creationDate.empty()) {
    throw InvalidInput("ccsds.creationDate", "must be given (UTC of the file's creation)");
  }
  requireTimeTag(m.creationDate, "ccsds.creationDate");
  for (std::size_t i = 0; i < m.comments.size(); ++i) {
    requireText(m.comments[i], "ccsds.comments[" + std::to_string(i) + "]", true);
  }
  Prepared p;
  p.epoch = requireTimeTag(m.epoch, "ccsds.epoch");
  p.tags = timeTags(t, states, p.epoch);
  return p;
}

// COMMENT lines of the metadata block that say what the frame is.
void appendFrameComments(std::string& out, const CcsdsMetadata& m) {
  appendComment(out, "t = 0 of the plan is " + m.epoch + " UTC.");
  if (m.frame == CcsdsFrame::RswRotating) {
    appendComment(out, "RSW_ROTATING: the rotating radial / along-track / orbit-normal frame");
    appendComment(out, "of CENTER_NAME (R away from the body it orbits, S along its orbital");
    appendComment(out, "velocity, W = R x S); velocities relative to the rotating frame.");
    appendComment(out, "From the CubePlan HCW frame (x, y, z): R = z, S = -x, W = -y.");
  } else {
    appendComment(out, "CUBEPLAN_LOCAL: no orbit (constant gravity or no external force);");
    appendComment(out, "the scenario frame itself, origin CENTER_NAME, axes unchanged.");
  }
}

void appendHeader(std::string& out, const char* versionKey, const char* version,
                  const CcsdsMetadata& m) {
  appendKey(out, versionKey, version);
  for (const std::string& c : m.comments) {
    appendComment(out, c);
  }
  appendKey(out, "CREATION_DATE", m.creationDate);
  appendKey(out, "ORIGINATOR", m.originator);
  out += '\n';
}

// ---- reading ---------------------------------------------------------------------------

struct Line {
  int number = 0;
  std::string text;  // trimmed
};

std::string trim(const std::string& s) {
  const std::size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) {
    return {};
  }
  const std::size_t b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

std::vector<Line> nonBlankLines(const std::string& text) {
  std::vector<Line> lines;
  std::istringstream in(text);
  std::string raw;
  int n = 0;
  while (std::getline(in, raw)) {
    ++n;
    std::string t = trim(raw);
    if (!t.empty()) {
      lines.push_back({n, std::move(t)});
    }
  }
  return lines;
}

bool isComment(const std::string& t) {
  return t.rfind("COMMENT", 0) == 0 && (t.size() == 7 || t[7] == ' ' || t[7] == '\t');
}

std::string commentText(const std::string& t) {
  return trim(t.substr(7));
}

// KEY = VALUE; false when the line has no '='.
bool keyValue(const std::string& t, std::string& key, std::string& value) {
  const std::size_t eq = t.find('=');
  if (eq == std::string::npos) {
    return false;
  }
  key = trim(t.substr(0, eq));
  value = trim(t.substr(eq + 1));
  return true;
}

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(int line, const std::string& problem) const {
    throw InvalidInput(source_, "line " + std::to_string(line) + ": " + problem);
  }
  [[noreturn]] void failAtEnd(const std::string& problem) const {
    throw InvalidInput(source_, problem);
  }

  // Records KEY = VALUE of a section, rejecting duplicates and keys not in `allowed`.
  void record(const Line& l, const std::string& key, const std::string& value,
              const std::vector<std::string>& allowed, const char* section) {
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      fail(l.number, "'" + key + "' is not a keyword of the " + section);
    }
    if (value.empty()) {
      fail(l.number, key + " has no value");
    }
    if (!values_.emplace(key, std::make_pair(value, l.number)).second) {
      fail(l.number, key + " appears twice");
    }
  }

  bool has(const std::string& key) const { return values_.count(key) > 0; }
  const std::string& value(const std::string& key) const { return values_.at(key).first; }
  int lineOf(const std::string& key) const { return values_.at(key).second; }

  void require(const std::vector<std::string>& keys, int line, const char* section) const {
    for (const std::string& k : keys) {
      if (!has(k)) {
        fail(line, section + std::string(" has no ") + k);
      }
    }
  }

  TimeTag timeOf(const std::string& key) const {
    const std::optional<TimeTag> tag = parseTimeTag(value(key));
    if (!tag) {
      fail(lineOf(key), key + " '" + value(key) + "' is not a CCSDS time tag");
    }
    return *tag;
  }

  CcsdsFrame frameOf(const std::string& key) const {
    const std::string& v = value(key);
    if (v == ccsdsFrameName(CcsdsFrame::RswRotating)) {
      return CcsdsFrame::RswRotating;
    }
    if (v == ccsdsFrameName(CcsdsFrame::Local)) {
      return CcsdsFrame::Local;
    }
    fail(lineOf(key), key + " '" + v + "' cannot be converted to the CubePlan frame (expected " +
                          ccsdsFrameName(CcsdsFrame::RswRotating) + " or " +
                          ccsdsFrameName(CcsdsFrame::Local) + ")");
  }

  // Fills the common fields and checks the time tags against START_TIME / STOP_TIME.
  void finish(CcsdsEphemeris& e, const std::vector<TimeTag>& tags,
              const std::vector<int>& lines) const {
    e.creationDate = value("CREATION_DATE");
    e.originator = value("ORIGINATOR");
    e.objectName = value("OBJECT_NAME");
    e.objectId = value("OBJECT_ID");
    e.timeSystem = value("TIME_SYSTEM");
    e.startTime = value("START_TIME");
    e.stopTime = value("STOP_TIME");
    const TimeTag start = timeOf("START_TIME");
    const TimeTag stop = timeOf("STOP_TIME");
    if (secondsBetween(start, stop) < 0.0) {
      fail(lineOf("STOP_TIME"), "STOP_TIME is before START_TIME");
    }
    if (tags.empty()) {
      failAtEnd("has no data lines");
    }
    constexpr double kSlack = 1e-9;  // s: the time tags are compared as written
    for (std::size_t k = 0; k < tags.size(); ++k) {
      const double t = secondsBetween(start, tags[k]);
      if (t < -kSlack || secondsBetween(tags[k], stop) < -kSlack) {
        fail(lines[k], "time tag outside START_TIME .. STOP_TIME");
      }
      if (k > 0 && t <= e.t.back()) {
        fail(lines[k], "time tags must increase");
      }
      e.t.push_back(t);
    }
  }

  const std::string& source() const { return source_; }

 private:
  std::string source_;
  std::map<std::string, std::pair<std::string, int>> values_;
};

// Splits a data line at blanks.
std::vector<std::string> fields(const std::string& t) {
  std::vector<std::string> out;
  std::istringstream in(t);
  std::string f;
  while (in >> f) {
    out.push_back(f);
  }
  return out;
}

bool number(const std::string& s, double& v) {
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0' && std::isfinite(v);
}

// Header: the version line first, then the header keywords until META_START. Returns the
// index of the META_START line.
std::size_t readHeader(Reader& r, const std::vector<Line>& lines, const char* versionKey,
                       const std::vector<std::string>& versions, CcsdsEphemeris& e) {
  if (lines.empty()) {
    r.failAtEnd("is empty");
  }
  std::string key, value;
  if (!keyValue(lines[0].text, key, value) || key != versionKey) {
    r.fail(lines[0].number, std::string("expected ") + versionKey + " = x.y as the first line");
  }
  if (std::find(versions.begin(), versions.end(), value) == versions.end()) {
    std::string list;
    for (const std::string& v : versions) {
      list += (list.empty() ? "" : ", ") + v;
    }
    r.fail(lines[0].number, std::string(versionKey) + " " + value +
                                " is not supported (this reader reads " + list + ")");
  }
  e.version = value;
  const std::vector<std::string> allowed = {"CREATION_DATE", "ORIGINATOR", "CLASSIFICATION",
                                            "MESSAGE_ID"};
  std::size_t i = 1;
  for (; i < lines.size() && lines[i].text != "META_START"; ++i) {
    const Line& l = lines[i];
    if (isComment(l.text)) {
      e.comments.push_back(commentText(l.text));
    } else if (keyValue(l.text, key, value)) {
      r.record(l, key, value, allowed, "header");
    } else {
      r.fail(l.number, "expected KEYWORD = value or META_START in the header");
    }
  }
  if (i == lines.size()) {
    r.failAtEnd("has no META_START");
  }
  r.require({"CREATION_DATE", "ORIGINATOR"}, lines[i].number, "the header");
  if (!parseTimeTag(r.value("CREATION_DATE"))) {
    r.fail(r.lineOf("CREATION_DATE"), "CREATION_DATE is not a CCSDS time tag");
  }
  return i;
}

// Metadata from META_START (at index i) to META_STOP; returns the index after META_STOP.
std::size_t readMetadata(Reader& r, const std::vector<Line>& lines, std::size_t i,
                         const std::vector<std::string>& allowed,
                         const std::vector<std::string>& required, CcsdsEphemeris& e) {
  const int startLine = lines[i].number;
  std::string key, value;
  for (++i; i < lines.size() && lines[i].text != "META_STOP"; ++i) {
    const Line& l = lines[i];
    if (isComment(l.text)) {
      e.comments.push_back(commentText(l.text));
    } else if (keyValue(l.text, key, value)) {
      r.record(l, key, value, allowed, "metadata");
    } else {
      r.fail(l.number, "expected KEYWORD = value or META_STOP in the metadata");
    }
  }
  if (i == lines.size()) {
    r.fail(startLine, "META_START without META_STOP");
  }
  r.require(required, lines[i].number, "the metadata");
  return i + 1;
}

void rejectSecondSegment(const Reader& r, const Line& l) {
  if (l.text == "META_START") {
    r.fail(l.number, "a second segment (META_START) is not supported by this reader");
  }
  if (l.text == "COVARIANCE_START") {
    r.fail(l.number, "covariance blocks are not supported by this reader");
  }
}

}  // namespace

// ---- public ----------------------------------------------------------------------------

CcsdsFrame ccsdsFrameFor(Environment::Model model) {
  return model == Environment::Model::Hcw ? CcsdsFrame::RswRotating : CcsdsFrame::Local;
}

const char* ccsdsFrameName(CcsdsFrame frame) {
  return frame == CcsdsFrame::RswRotating ? "RSW_ROTATING" : "CUBEPLAN_LOCAL";
}

Eigen::Matrix3d ccsdsFrameRotation(CcsdsFrame frame) {
  if (frame == CcsdsFrame::Local) {
    return Eigen::Matrix3d::Identity();
  }
  Eigen::Matrix3d F;
  F << 0, 0, 1,  // R = z
      -1, 0, 0,  // S = −x
      0, -1, 0;  // W = −y
  return F;
}

double ccsdsSecondsBetween(const std::string& from, const std::string& to,
                           const std::string& field) {
  return secondsBetween(requireTimeTag(from, field), requireTimeTag(to, field));
}

std::string oemText(const std::vector<double>& t, const std::vector<State>& states,
                    const CcsdsMetadata& m) {
  const Prepared p = prepare(t, states, m);
  const Eigen::Matrix3d F = ccsdsFrameRotation(m.frame);
  std::string out;
  out.reserve(2000 + t.size() * 180);
  appendHeader(out, "CCSDS_OEM_VERS", "2.0", m);
  out += "META_START\n";
  appendFrameComments(out, m);
  appendKey(out, "OBJECT_NAME", m.objectName);
  appendKey(out, "OBJECT_ID", m.objectId);
  appendKey(out, "CENTER_NAME", m.centerName);
  appendKey(out, "REF_FRAME", ccsdsFrameName(m.frame));
  appendKey(out, "TIME_SYSTEM", "UTC");
  appendKey(out, "START_TIME", p.tags.front());
  appendKey(out, "STOP_TIME", p.tags.back());
  out += "META_STOP\n\n";
  appendComment(out, "epoch, position (km), velocity (km/s)");
  for (std::size_t k = 0; k < t.size(); ++k) {
    const Eigen::Vector3d x = F * states[k].x / kMetresPerKm;
    const Eigen::Vector3d v = F * states[k].v / kMetresPerKm;
    out += p.tags[k];
    for (int i = 0; i < 3; ++i) {
      appendNumber(out, x[i]);
    }
    for (int i = 0; i < 3; ++i) {
      appendNumber(out, v[i]);
    }
    out += '\n';
  }
  return out;
}

std::string aemText(const std::vector<double>& t, const std::vector<State>& states,
                    const CcsdsMetadata& m) {
  const Prepared p = prepare(t, states, m);
  const Eigen::Matrix3d F = ccsdsFrameRotation(m.frame);
  std::string out;
  out.reserve(2000 + t.size() * 200);
  appendHeader(out, "CCSDS_AEM_VERS", "1.0", m);
  out += "META_START\n";
  appendFrameComments(out, m);
  appendComment(out, "Quaternion from REF_FRAME_A to REF_FRAME_B (the rotation carrying the");
  appendComment(out, "frame's axes onto the body axes), scalar QC last; body rates of");
  appendComment(out, "SC_BODY_1 relative to REF_FRAME_A in body axes, deg/s.");
  appendKey(out, "OBJECT_NAME", m.objectName);
  appendKey(out, "OBJECT_ID", m.objectId);
  appendKey(out, "CENTER_NAME", m.centerName);
  appendKey(out, "REF_FRAME_A", ccsdsFrameName(m.frame));
  appendKey(out, "REF_FRAME_B", "SC_BODY_1");
  appendKey(out, "ATTITUDE_DIR", "A2B");
  appendKey(out, "TIME_SYSTEM", "UTC");
  appendKey(out, "START_TIME", p.tags.front());
  appendKey(out, "STOP_TIME", p.tags.back());
  appendKey(out, "ATTITUDE_TYPE", "QUATERNION/RATE");
  appendKey(out, "QUATERNION_TYPE", "LAST");
  appendKey(out, "RATE_FRAME", "REF_FRAME_B");
  out += "META_STOP\n\nDATA_START\n";
  Eigen::Quaterniond previous = Eigen::Quaterniond::Identity();
  for (std::size_t k = 0; k < t.size(); ++k) {
    Eigen::Quaterniond q = so3::toQuaternion(F * states[k].R);  // qw ≥ 0
    if (k > 0 && q.coeffs().dot(previous.coeffs()) < 0.0) {
      q.coeffs() = -q.coeffs();  // same hemisphere as the previous sample
    }
    previous = q;
    const Eigen::Vector3d w = states[k].w * kDegPerRad;
    out += p.tags[k];
    appendNumber(out, q.x());
    appendNumber(out, q.y());
    appendNumber(out, q.z());
    appendNumber(out, q.w());
    for (int i = 0; i < 3; ++i) {
      appendNumber(out, w[i]);
    }
    out += '\n';
  }
  out += "DATA_STOP\n";
  return out;
}

OemEphemeris parseOem(const std::string& text, const std::string& source) {
  Reader r(source);
  OemEphemeris e;
  const std::vector<Line> lines = nonBlankLines(text);
  for (const Line& l : lines) {
    if (l.text.size() > kMaxLine) {
      r.fail(l.number, "longer than 254 characters");
    }
  }
  std::size_t i = readHeader(r, lines, "CCSDS_OEM_VERS", {"1.0", "2.0", "3.0"}, e);
  i = readMetadata(r, lines, i,
                   {"OBJECT_NAME", "OBJECT_ID", "CENTER_NAME", "REF_FRAME", "REF_FRAME_EPOCH",
                    "TIME_SYSTEM", "START_TIME", "USEABLE_START_TIME", "USEABLE_STOP_TIME",
                    "STOP_TIME", "INTERPOLATION", "INTERPOLATION_DEGREE"},
                   {"OBJECT_NAME", "OBJECT_ID", "CENTER_NAME", "REF_FRAME", "TIME_SYSTEM",
                    "START_TIME", "STOP_TIME"},
                   e);
  e.centerName = r.value("CENTER_NAME");
  e.frame = r.frameOf("REF_FRAME");
  const Eigen::Matrix3d Ft = ccsdsFrameRotation(e.frame).transpose();
  std::vector<TimeTag> tags;
  std::vector<int> tagLines;
  for (; i < lines.size(); ++i) {
    const Line& l = lines[i];
    if (isComment(l.text)) {
      e.comments.push_back(commentText(l.text));
      continue;
    }
    rejectSecondSegment(r, l);
    const std::vector<std::string> f = fields(l.text);
    if (f.size() != 7 && f.size() != 10) {
      r.fail(l.number,
             "expected an ephemeris line 'epoch X Y Z X_DOT Y_DOT Z_DOT' (7 or 10 "
             "fields), found " +
                 std::to_string(f.size()) + " field(s)");
    }
    const std::optional<TimeTag> tag = parseTimeTag(f[0]);
    if (!tag) {
      r.fail(l.number, "'" + f[0] + "' is not a CCSDS time tag");
    }
    double v[6];
    for (int k = 0; k < 6; ++k) {
      if (!number(f[k + 1], v[k])) {
        r.fail(l.number,
               "field " + std::to_string(k + 2) + " '" + f[k + 1] + "' is not a finite number");
      }
    }
    for (std::size_t k = 7; k < f.size(); ++k) {
      double a = 0.0;
      if (!number(f[k], a)) {
        r.fail(l.number,
               "field " + std::to_string(k + 1) + " '" + f[k] + "' is not a finite number");
      }
    }
    tags.push_back(*tag);
    tagLines.push_back(l.number);
    e.position.push_back(Ft * Eigen::Vector3d(v[0], v[1], v[2]) * kMetresPerKm);
    e.velocity.push_back(Ft * Eigen::Vector3d(v[3], v[4], v[5]) * kMetresPerKm);
  }
  r.finish(e, tags, tagLines);
  return e;
}

AemEphemeris parseAem(const std::string& text, const std::string& source) {
  Reader r(source);
  AemEphemeris e;
  const std::vector<Line> lines = nonBlankLines(text);
  for (const Line& l : lines) {
    if (l.text.size() > kMaxLine) {
      r.fail(l.number, "longer than 254 characters");
    }
  }
  std::size_t i = readHeader(r, lines, "CCSDS_AEM_VERS", {"1.0"}, e);
  const int metaLine = lines[i].number;
  i = readMetadata(r, lines, i,
                   {"OBJECT_NAME", "OBJECT_ID", "CENTER_NAME", "REF_FRAME_A", "REF_FRAME_B",
                    "ATTITUDE_DIR", "TIME_SYSTEM", "START_TIME", "USEABLE_START_TIME",
                    "USEABLE_STOP_TIME", "STOP_TIME", "ATTITUDE_TYPE", "QUATERNION_TYPE",
                    "EULER_ROT_SEQ", "RATE_FRAME", "INTERPOLATION_METHOD", "INTERPOLATION_DEGREE"},
                   {"OBJECT_NAME", "OBJECT_ID", "REF_FRAME_A", "REF_FRAME_B", "ATTITUDE_DIR",
                    "TIME_SYSTEM", "START_TIME", "STOP_TIME", "ATTITUDE_TYPE"},
                   e);
  e.centerName = r.has("CENTER_NAME") ? r.value("CENTER_NAME") : "";
  // Which of A and B is the body frame.
  auto isBody = [](const std::string& f) {
    return f.size() == 9 && f.rfind("SC_BODY_", 0) == 0 && f[8] >= '0' && f[8] <= '9';
  };
  const bool bodyIsB = isBody(r.value("REF_FRAME_B"));
  if (!bodyIsB && !isBody(r.value("REF_FRAME_A"))) {
    r.fail(r.lineOf("REF_FRAME_B"), "neither REF_FRAME_A nor REF_FRAME_B is SC_BODY_n");
  }
  const std::string frameKey = bodyIsB ? "REF_FRAME_A" : "REF_FRAME_B";
  e.frame = r.frameOf(frameKey);
  const std::string& dir = r.value("ATTITUDE_DIR");
  if (dir != "A2B" && dir != "B2A") {
    r.fail(r.lineOf("ATTITUDE_DIR"), "ATTITUDE_DIR must be A2B or B2A");
  }
  // The quaternion is the one from the frame to the body (ADM annex F2: its rotation
  // carries the frame's axes onto the body axes) when the direction runs frame → body.
  const bool frameToBody = (dir == "A2B") == bodyIsB;
  const std::string& type = r.value("ATTITUDE_TYPE");
  const bool withRates = type == "QUATERNION/RATE";
  if (type != "QUATERNION" && !withRates) {
    r.fail(r.lineOf("ATTITUDE_TYPE"),
           "ATTITUDE_TYPE " + type + " is not supported (QUATERNION or QUATERNION/RATE)");
  }
  if (!r.has("QUATERNION_TYPE")) {
    r.fail(metaLine, "the metadata has no QUATERNION_TYPE (FIRST or LAST)");
  }
  const std::string& qtype = r.value("QUATERNION_TYPE");
  if (qtype != "FIRST" && qtype != "LAST") {
    r.fail(r.lineOf("QUATERNION_TYPE"), "QUATERNION_TYPE must be FIRST or LAST");
  }
  const bool scalarFirst = qtype == "FIRST";
  bool ratesInBody = true;
  if (withRates) {
    if (!frameToBody) {
      r.fail(r.lineOf("ATTITUDE_DIR"),
             "rates are read only for a rotation from the reference frame to the body");
    }
    if (!r.has("RATE_FRAME")) {
      r.fail(metaLine, "the metadata has no RATE_FRAME (REF_FRAME_A or REF_FRAME_B)");
    }
    const std::string& rf = r.value("RATE_FRAME");
    if (rf != "REF_FRAME_A" && rf != "REF_FRAME_B") {
      r.fail(r.lineOf("RATE_FRAME"), "RATE_FRAME must be REF_FRAME_A or REF_FRAME_B");
    }
    ratesInBody = (rf == "REF_FRAME_B") == bodyIsB;
  }
  const Eigen::Matrix3d Ft = ccsdsFrameRotation(e.frame).transpose();
  if (i >= lines.size() || lines[i].text != "DATA_START") {
    r.fail(i < lines.size() ? lines[i].number : lines.back().number,
           "expected DATA_START after META_STOP");
  }
  const std::size_t expected = withRates ? 8 : 5;
  std::vector<TimeTag> tags;
  std::vector<int> tagLines;
  bool stopped = false;
  for (++i; i < lines.size(); ++i) {
    const Line& l = lines[i];
    if (isComment(l.text)) {
      e.comments.push_back(commentText(l.text));
      continue;
    }
    if (stopped) {
      rejectSecondSegment(r, l);
      r.fail(l.number, "text after DATA_STOP");
    }
    if (l.text == "DATA_STOP") {
      stopped = true;
      continue;
    }
    const std::vector<std::string> f = fields(l.text);
    if (f.size() != expected) {
      r.fail(l.number, "expected " + std::to_string(expected) + " fields for " + type + ", found " +
                           std::to_string(f.size()));
    }
    const std::optional<TimeTag> tag = parseTimeTag(f[0]);
    if (!tag) {
      r.fail(l.number, "'" + f[0] + "' is not a CCSDS time tag");
    }
    double v[7] = {};
    for (std::size_t k = 1; k < f.size(); ++k) {
      if (!number(f[k], v[k - 1])) {
        r.fail(l.number,
               "field " + std::to_string(k + 1) + " '" + f[k] + "' is not a finite number");
      }
    }
    const Eigen::Quaterniond q = scalarFirst ? Eigen::Quaterniond(v[0], v[1], v[2], v[3])
                                             : Eigen::Quaterniond(v[3], v[0], v[1], v[2]);
    if (q.norm() < 0.5 || q.norm() > 1.5) {
      r.fail(l.number, "the quaternion is not a unit quaternion");
    }
    const Eigen::Matrix3d Rq = q.normalized().toRotationMatrix();
    // Body → frame-A matrix (its columns are the body axes in frame-A coordinates).
    const Eigen::Matrix3d bodyToFrame = frameToBody ? Rq : Eigen::Matrix3d(Rq.transpose());
    Eigen::Vector3d w = Eigen::Vector3d::Zero();
    if (withRates) {
      w = Eigen::Vector3d(v[4], v[5], v[6]) / kDegPerRad;
      if (!ratesInBody) {
        w = bodyToFrame.transpose() * w;
      }
    }
    tags.push_back(*tag);
    tagLines.push_back(l.number);
    e.attitude.push_back(Ft * bodyToFrame);
    e.rate.push_back(w);
  }
  if (!stopped) {
    r.failAtEnd("has no DATA_STOP");
  }
  r.finish(e, tags, tagLines);
  return e;
}

}  // namespace cubeplan::planner
