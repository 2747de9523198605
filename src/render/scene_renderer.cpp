#include "render/scene_renderer.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "util/input_error.hpp"

namespace intman {
namespace {

const cv::Scalar kGround(38, 38, 38);
const cv::Scalar kLane(88, 88, 88);
const cv::Scalar kJunction(70, 70, 70);
const cv::Scalar kMarking(200, 200, 200);
const cv::Scalar kZone(0, 215, 255);  // the padded conflict zone's ends
const cv::Scalar kText(235, 235, 235);
const cv::Scalar kLabelInk(25, 25, 25);  // on a robot's phase colour
constexpr int kLabelFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kLabelMinScale = 0.25, kLabelMaxScale = 0.45;
const cv::Scalar kHud(20, 20, 20);
// Pixels this far off the canvas are not drawn: a pose far outside the
// network (an edited trajectories.csv) must not overflow OpenCV's int maths.
constexpr double kFarOffCanvasPx = 1e6;

bool FarOff(const cv::Point2d& p) {
  return !(std::fabs(p.x) < kFarOffCanvasPx && std::fabs(p.y) < kFarOffCanvasPx);
}

Point2 Direction(double heading_deg) {
  const double h = heading_deg * std::numbers::pi / 180.0;
  return {std::sin(h), std::cos(h)};  // navigational: 0 = +y, clockwise
}

std::vector<Point2> AllPoints(const RunScene& scene) {
  std::vector<Point2> out;
  for (const auto& [id, lane] : scene.lanes)
    for (const auto& piece : lane.shape.pieces())
      out.insert(out.end(), piece.points.begin(), piece.points.end());
  return out;
}

}  // namespace

cv::Scalar PhaseColor(DrawnPhase phase) {
  switch (phase) {
    case DrawnPhase::kProvisional:
      return {0, 165, 255};  // orange
    case DrawnPhase::kCoordinated:
      return {230, 140, 30};  // blue
    case DrawnPhase::kInside:
      return {60, 30, 220};  // red
  }
  return {255, 255, 255};
}

cv::Scalar FaultColor(SceneFaultKind kind) {
  switch (kind) {
    case SceneFaultKind::kStall:
      return {255, 0, 255};  // magenta
    case SceneFaultKind::kLag:
      return {255, 255, 0};  // cyan
    case SceneFaultKind::kClosure:
      return {40, 40, 235};  // red
  }
  return {255, 255, 255};
}

SceneView::SceneView(const RunScene& scene, cv::Size canvas) {
  hud_ = std::max(40, canvas.height / 14);
  double min_x = std::numeric_limits<double>::infinity(), max_x = -min_x, min_y = min_x,
         max_y = -min_x;
  for (const Point2& p : AllPoints(scene)) {
    min_x = std::min(min_x, p.x);
    max_x = std::max(max_x, p.x);
    min_y = std::min(min_y, p.y);
    max_y = std::max(max_y, p.y);
  }
  const double margin = 20.0;
  const double w = canvas.width - 2 * margin, h = canvas.height - hud_ - 2 * margin;
  scale_ = std::min(w / std::max(max_x - min_x, 1e-6), h / std::max(max_y - min_y, 1e-6));
  left_ = margin + (w - (max_x - min_x) * scale_) / 2;
  top_ = hud_ + margin + (h - (max_y - min_y) * scale_) / 2;
  min_x_ = min_x;
  max_y_ = max_y;
}

cv::Point2d SceneView::ToPixel(Point2 p) const {
  return {left_ + (p.x - min_x_) * scale_, top_ + (max_y_ - p.y) * scale_};
}

SceneRenderer::SceneRenderer(const RunScene& scene, cv::Size canvas)
    : scene_(scene), view_(scene, canvas) {
  if (canvas.width < 320 || canvas.height < 240)
    throw InputError(
        fmt::format("--size {}x{}: a video is at least 320x240", canvas.width, canvas.height));
  background_ = cv::Mat(canvas, CV_8UC3, kGround);
  DrawBackground();
  for (const auto& [id, r] : scene.robots)
    if (r.t_exit) exits_.push_back(*r.t_exit);
  std::sort(exits_.begin(), exits_.end());
}

void SceneRenderer::DrawBackground() {
  cv::Mat& img = background_;
  const double s = view_.pixels_per_m();
  auto to = [&](Point2 p) {
    const cv::Point2d q = view_.ToPixel(p);
    return cv::Point(cvRound(q.x), cvRound(q.y));
  };
  for (const SceneJunction& j : scene_.junctions) {
    if (j.shape.size() < 3) continue;
    std::vector<cv::Point> poly;
    for (const Point2& p : j.shape) poly.push_back(to(p));
    cv::fillPoly(img, std::vector<std::vector<cv::Point>>{poly}, kJunction, cv::LINE_AA);
  }
  // Lanes as bands of their width, then their centre lines.
  // (Quadrilaterals, not thick lines: those have round caps past the RoI.)
  for (const auto& [id, lane] : scene_.lanes)
    for (const auto& piece : lane.shape.pieces())
      for (size_t j = 0; j + 1 < piece.points.size(); ++j) {
        const Point2 a = piece.points[j], b = piece.points[j + 1];
        const double len = std::hypot(b.x - a.x, b.y - a.y);
        if (!(len > 0)) continue;
        const double hw = lane.width_m / 2;
        const Point2 n{-(b.y - a.y) / len * hw, (b.x - a.x) / len * hw};
        const std::vector<cv::Point> quad{to({a.x + n.x, a.y + n.y}), to({b.x + n.x, b.y + n.y}),
                                          to({b.x - n.x, b.y - n.y}), to({a.x - n.x, a.y - n.y})};
        cv::fillConvexPoly(img, quad, kLane, cv::LINE_AA);
      }
  for (const auto& [id, lane] : scene_.lanes)
    for (const auto& piece : lane.shape.pieces())
      for (size_t j = 0; j + 1 < piece.points.size(); ++j)
        cv::line(img, to(piece.points[j]), to(piece.points[j + 1]), cv::Scalar(110, 110, 110), 1,
                 cv::LINE_AA);
  // Across each lane: the RoI's ends (white) and the padded conflict zone's
  // ends (yellow); an arrow on the approach gives the direction of travel.
  for (const auto& [id, lane] : scene_.lanes) {
    auto across = [&](double x, const cv::Scalar& colour, int thickness) {
      const PlanePose p = lane.shape.PoseAt(x, 0.0);
      const Point2 d = Direction(p.heading_deg), n{-d.y, d.x};
      const double half = lane.width_m / 2;
      cv::line(img, to({p.x_m + n.x * half, p.y_m + n.y * half}),
               to({p.x_m - n.x * half, p.y_m - n.y * half}), colour, thickness, cv::LINE_AA);
    };
    const double a = lane.zone_entry_offset_m;
    across(lane.shape.x_min() + 1e-9, kMarking, 2);
    across(lane.shape.x_max() - 1e-9, kMarking, 2);
    across(-a, kZone, 1);
    across(lane.intersection_length_m - a, kZone, 1);
    const double mid = lane.shape.x_min() / 2;
    const double half = std::min(0.4, -lane.shape.x_min() / 6);  // a third of the approach at most
    const cv::Point tail = to(lane.shape.At(mid - half).p), head = to(lane.shape.At(mid + half).p);
    const double len_px = std::max(1.0, cv::norm(head - tail));
    cv::arrowedLine(img, tail, head, kMarking, 1, cv::LINE_AA, 0, std::min(0.5, 7.0 / len_px));
  }
  // A network's junctions by name, beside their polygon's top right corner.
  if (scene_.junctions.size() > 1)
    for (const SceneJunction& j : scene_.junctions) {
      if (j.shape.empty()) continue;
      Point2 corner = j.shape.front();
      for (const Point2& p : j.shape) corner = {std::max(corner.x, p.x), std::max(corner.y, p.y)};
      cv::putText(img, j.id, to(corner) + cv::Point(3, -3), cv::FONT_HERSHEY_SIMPLEX, 0.45, kText,
                  1, cv::LINE_AA);
    }
  // Scale bar: the largest of 0.5, 1, 2, 5, 10 m under a sixth of the width.
  double bar = 0.5;
  for (const double b : {1.0, 2.0, 5.0, 10.0, 20.0, 50.0})
    if (b * s <= img.cols / 6.0) bar = b;
  const cv::Point origin(20, img.rows - 20);
  const cv::Point end(origin.x + static_cast<int>(std::lround(bar * s)), origin.y);
  cv::line(img, origin, end, kText, 2);
  cv::line(img, origin + cv::Point(0, -5), origin + cv::Point(0, 5), kText, 2);
  cv::line(img, end + cv::Point(0, -5), end + cv::Point(0, 5), kText, 2);
  cv::putText(img, fmt::format("{} m", bar), origin + cv::Point(0, -10), cv::FONT_HERSHEY_SIMPLEX,
              0.45, kText, 1, cv::LINE_AA);
  // The heads-up strip; the legend in the bottom right corner.
  cv::rectangle(img, cv::Rect(0, 0, img.cols, view_.hud_height()), kHud, cv::FILLED);
  DrawLegend();
}

// The phases, and above them the kinds of fault the run has (none: the
// legend of a run before faults existed).
void SceneRenderer::DrawLegend() {
  cv::Mat& img = background_;
  bool has[3] = {false, false, false};
  for (const SceneFault& f : scene_.faults) has[static_cast<int>(f.kind)] = true;
  const bool announced = std::any_of(scene_.faults.begin(), scene_.faults.end(),
                                     [](const SceneFault& f) { return f.t_known && f.announced; });
  const int rows = has[0] + has[1] + has[2] + (has[2] && announced);
  const int x = img.cols - 170;
  int y = img.rows - 44 - (3 + rows) * 18;
  auto entry = [&](const cv::Scalar& colour, const char* name, bool hatched) {
    y += 18;
    const cv::Rect box(x, y - 6, 12, 12);
    if (hatched) {
      cv::rectangle(img, box, colour, 1);
      cv::line(img, box.tl(), box.br() - cv::Point(1, 1), colour, 1);
    } else {
      cv::rectangle(img, box, colour, cv::FILLED);
    }
    cv::putText(img, name, cv::Point(x + 18, y + 5), cv::FONT_HERSHEY_SIMPLEX, 0.42, kText, 1,
                cv::LINE_AA);
  };
  if (has[0]) entry(FaultColor(SceneFaultKind::kStall), "stalled (STALL)", false);
  if (has[1]) entry(FaultColor(SceneFaultKind::kLag), "lagging (LAG)", false);
  if (has[2]) entry(FaultColor(SceneFaultKind::kClosure), "closed", false);
  if (has[2] && announced) entry(FaultColor(SceneFaultKind::kClosure), "closure announced", true);
  entry(PhaseColor(DrawnPhase::kProvisional), "provisional", false);
  entry(PhaseColor(DrawnPhase::kCoordinated), "coordinated", false);
  entry(PhaseColor(DrawnPhase::kInside), "in the intersection", false);
  cv::putText(img, "p: priority, #: rank in the crossing order", cv::Point(img.cols - 290, y + 24),
              cv::FONT_HERSHEY_SIMPLEX, 0.4, kText, 1, cv::LINE_AA);
}

std::optional<SceneFaultKind> SceneRenderer::RobotFaultAt(int robot, double t) const {
  std::optional<SceneFaultKind> out;
  for (const SceneFault& f : scene_.faults)
    if (f.kind != SceneFaultKind::kClosure && f.robot == robot && f.ActiveAt(t))
      if (!out || f.kind == SceneFaultKind::kStall) out = f.kind;
  return out;
}

void SceneRenderer::FillStretch(const ClosedStretch& stretch, cv::Mat& mask) const {
  const SceneLane& lane = scene_.lanes.at(stretch.lane);
  const LanePathShape& shape = lane.shape;
  // Path coordinate = controller x - a (docs/design.md §2.1); the band's samples: its ends,
  // every vertex of the path between them (a chord turn's corner), and
  // points 5 cm apart along curves.
  const double a = lane.zone_entry_offset_m;
  const double lo = std::clamp(stretch.from_m - a, shape.x_min(), shape.x_max());
  const double hi = std::clamp(stretch.to_m - a, shape.x_min(), shape.x_max());
  if (!(hi > lo)) return;
  std::vector<double> xs{lo, hi};
  for (double x = lo + 0.05; x < hi; x += 0.05) xs.push_back(x);
  for (const auto& piece : shape.pieces())
    for (const double arc : piece.arc)
      if (const double x = piece.x0 + arc / piece.factor; x > lo && x < hi) xs.push_back(x);
  std::sort(xs.begin(), xs.end());
  const double hw = lane.width_m / 2;
  for (size_t i = 0; i + 1 < xs.size(); ++i) {
    const Point2 p = shape.At(xs[i]).p, q = shape.At(xs[i + 1], false).p;
    const double len = std::hypot(q.x - p.x, q.y - p.y);
    if (!(len > 1e-9)) continue;
    const Point2 n{-(q.y - p.y) / len * hw, (q.x - p.x) / len * hw};
    std::vector<cv::Point> quad;
    for (const Point2& c : {Point2{p.x + n.x, p.y + n.y}, Point2{q.x + n.x, q.y + n.y},
                            Point2{q.x - n.x, q.y - n.y}, Point2{p.x - n.x, p.y - n.y}}) {
      const cv::Point2d px = view_.ToPixel(c);
      if (FarOff(px)) return;
      quad.emplace_back(cvRound(px.x), cvRound(px.y));
    }
    cv::fillConvexPoly(mask, quad, cv::Scalar(255), cv::LINE_8);
  }
}

void SceneRenderer::DrawClosures(double t, cv::Mat& frame) const {
  cv::Mat closed, announced;
  for (const SceneFault& f : scene_.faults) {
    if (f.kind != SceneFaultKind::kClosure) continue;
    cv::Mat* mask = f.ActiveAt(t) ? &closed : f.AnnouncedAt(t) ? &announced : nullptr;
    if (mask == nullptr) continue;
    if (mask->empty()) *mask = cv::Mat::zeros(frame.size(), CV_8UC1);
    for (const ClosedStretch& s : f.region) FillStretch(s, *mask);
  }
  const cv::Scalar red = FaultColor(SceneFaultKind::kClosure);
  if (!closed.empty()) {  // translucent: the lane's markings show through
    cv::Mat mixed;
    cv::addWeighted(frame, 0.45, cv::Mat(frame.size(), frame.type(), red), 0.55, 0.0, mixed);
    mixed.copyTo(frame, closed);
  }
  if (!announced.empty()) {  // outlined and hatched: not closed yet
    cv::Mat hatch = cv::Mat::zeros(frame.size(), CV_8UC1);
    for (int d = -frame.rows; d < frame.cols; d += 8)
      cv::line(hatch, {d, frame.rows}, {d + frame.rows, 0}, cv::Scalar(255), 1);
    cv::bitwise_and(hatch, announced, hatch);
    frame.setTo(red, hatch);
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(announced, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    cv::drawContours(frame, contours, -1, red, 2, cv::LINE_AA);
  }
}

std::vector<DrawnRobot> SceneRenderer::Robots(const TrajectoryStep& step) const {
  std::vector<DrawnRobot> out;
  out.reserve(step.robots.size());
  for (const TrajectoryRow& row : step.robots) {
    const std::optional<int> lane_id = SceneLaneOf(scene_, row.junction, row.lane);
    const auto robot_it = scene_.robots.find(row.robot);
    if (!lane_id || robot_it == scene_.robots.end()) continue;
    const SceneLane& lane = scene_.lanes.at(*lane_id);
    const SceneRobot& robot = robot_it->second;
    DrawnRobot d;
    d.id = row.robot;
    d.lane = *lane_id;
    d.pose =
        row.pose ? *row.pose : lane.shape.PoseAt(row.x - lane.zone_entry_offset_m, robot.length_m);
    const bool inside = InsideIntersection(lane, robot, row.x);
    d.phase = row.phase == TrajectoryPhase::kProvisional ? DrawnPhase::kProvisional
              : inside                                   ? DrawnPhase::kInside
                                                         : DrawnPhase::kCoordinated;
    const Point2 dir = Direction(d.pose.heading_deg);
    d.centre = {d.pose.x_m - dir.x * robot.length_m / 2, d.pose.y_m - dir.y * robot.length_m / 2};
    out.push_back(d);
  }
  return out;
}

int SceneRenderer::ExitedBy(double t) const {
  return static_cast<int>(std::upper_bound(exits_.begin(), exits_.end(), t + 1e-9) -
                          exits_.begin());
}

void SceneRenderer::Draw(double t, const TrajectoryStep& step, cv::Mat& frame) const {
  background_.copyTo(frame);
  const std::vector<DrawnRobot> robots = Robots(step);
  // The crossing order of each junction: its coordinated robots that have
  // not entered yet, by their planned entry.
  std::map<std::string, std::vector<std::pair<double, int>>> order;
  int n_provisional = 0, n_coordinated = 0;
  for (const DrawnRobot& d : robots) {
    if (d.phase == DrawnPhase::kProvisional) {
      ++n_provisional;
      continue;
    }
    ++n_coordinated;
    const auto t_enter = EnterTimeOn(scene_.robots.at(d.id), d.lane);
    if (t_enter && *t_enter > t)
      order[scene_.lanes.at(d.lane).junction].emplace_back(*t_enter, d.id);
  }
  for (auto& [junction, o] : order) std::sort(o.begin(), o.end());
  auto rank_of = [&](const DrawnRobot& d) -> int {
    const auto it = order.find(scene_.lanes.at(d.lane).junction);
    if (it == order.end()) return 0;
    for (size_t i = 0; i < it->second.size(); ++i)
      if (it->second[i].second == d.id) return static_cast<int>(i) + 1;
    return 0;
  };
  auto to = [&](Point2 p) { return view_.ToPixel(p); };
  if (!scene_.faults.empty()) DrawClosures(t, frame);
  std::vector<std::pair<cv::Point, SceneFaultKind>> fault_labels;  // above a body's top
  for (const DrawnRobot& d : robots) {
    const SceneRobot& r = scene_.robots.at(d.id);
    const Point2 dir = Direction(d.pose.heading_deg), n{-dir.y, dir.x};
    const double hw = r.width_m / 2;
    const Point2 f{d.pose.x_m, d.pose.y_m};
    const Point2 b{f.x - dir.x * r.length_m, f.y - dir.y * r.length_m};
    const cv::Point2d corners[4] = {
        to({f.x + n.x * hw, f.y + n.y * hw}), to({f.x - n.x * hw, f.y - n.y * hw}),
        to({b.x - n.x * hw, b.y - n.y * hw}), to({b.x + n.x * hw, b.y + n.y * hw})};
    if (std::any_of(std::begin(corners), std::end(corners), FarOff)) continue;
    std::vector<cv::Point> poly;
    for (const auto& q : corners) poly.emplace_back(cvRound(q.x), cvRound(q.y));
    const std::optional<SceneFaultKind> fault = RobotFaultAt(d.id, t);
    cv::fillConvexPoly(frame, poly, fault ? FaultColor(*fault) : PhaseColor(d.phase), cv::LINE_8);
    if (fault) {
      const auto top =
          std::min_element(poly.begin(), poly.end(), [](auto& p, auto& q) { return p.y < q.y; });
      fault_labels.emplace_back(cv::Point(cvRound(to(d.centre).x), top->y - 4), *fault);
    }
    // The front edge, so that heading reads at a glance.
    cv::line(frame, poly[0], poly[1], cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  // Labels inside each body, so that they never fall on a neighbour: the rank
  // above the body's centre row, the priority below it (the centre pixel keeps
  // the phase colour), as large as the body holds; left out where it is too
  // small for legible text.
  for (const DrawnRobot& d : robots) {
    const SceneRobot& r = scene_.robots.at(d.id);
    const double side_px = std::min(r.length_m, r.width_m) * view_.pixels_per_m();
    const cv::Point2d centre = view_.ToPixel(d.centre);
    if (FarOff(centre)) continue;
    const cv::Point c(cvRound(centre.x), cvRound(centre.y));
    const int rank = rank_of(d);
    const std::string priority = fmt::format("p{:g}", r.priority);
    const std::string rank_text = rank > 0 ? fmt::format("#{}", rank) : std::string();
    int baseline = 0;  // at scale 1: the text sizes scale linearly
    const cv::Size unit = cv::getTextSize(rank_text.size() > priority.size() ? rank_text : priority,
                                          kLabelFont, 1.0, 1, &baseline);
    constexpr int kGap = 2;  // pixels between a line and the centre row
    const double scale = std::min({kLabelMaxScale, (side_px - 4) / unit.width,
                                   (side_px / 2 - kGap - 1) / (unit.height + baseline)});
    if (scale < kLabelMinScale) continue;
    auto put = [&](const std::string& text, bool above) {
      int b = 0;
      const cv::Size ts = cv::getTextSize(text, kLabelFont, scale, 1, &b);
      const int y = above ? c.y - kGap - b : c.y + kGap + ts.height;
      cv::putText(frame, text, cv::Point(c.x - ts.width / 2, y), kLabelFont, scale, kLabelInk, 1,
                  cv::LINE_AA);
    };
    if (!rank_text.empty()) put(rank_text, true);
    put(priority, false);
  }
  for (const auto& [at, kind] : fault_labels) {  // dark-edged, legible on any ground
    const char* text = kind == SceneFaultKind::kStall ? "STALL" : "LAG";
    int b = 0;
    const cv::Size ts = cv::getTextSize(text, kLabelFont, 0.4, 1, &b);
    const cv::Point org(at.x - ts.width / 2, at.y);
    cv::putText(frame, text, org, kLabelFont, 0.4, kHud, 3, cv::LINE_AA);
    cv::putText(frame, text, org, kLabelFont, 0.4, FaultColor(kind), 1, cv::LINE_AA);
  }
  const double period = scene_.coordination_period_s;
  std::string hud = fmt::format("t = {:.1f} s   {} / {} / {}   |V_p| = {}   |V_s| = {}   exited {}",
                                t, scene_.scenario, scene_.policy, scene_.backend, n_provisional,
                                n_coordinated, ExitedBy(t));
  if (period > 0)
    hud +=
        fmt::format("   next coordination {:.1f} s", (std::floor(t / period + 1e-9) + 1) * period);
  cv::putText(frame, hud, cv::Point(12, view_.hud_height() / 2 + 6), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              kText, 1, cv::LINE_AA);
}

}  // namespace intman
