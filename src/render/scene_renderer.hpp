#pragma once
// One frame of a run: a top-down view drawn from the run's own network (lane
// shapes of its .net.xml, the junction, the RoI and the padded conflict zone,
// a scale bar) with each robot as an oriented rectangle at its pose, coloured
// by phase and labelled with its priority and its rank in the crossing order,
// under a heads-up line (time, policy, |V_p|, |V_s|, exited, next coordination).
// A network run shows every junction, each named, and each junction's own
// crossing order.
// A run's faults (faults.csv, docs/design.md §17.3) are drawn while they are
// in effect: a stalled or lagging robot in a colour of its own, labelled
// STALL or LAG; a closed stretch of a lane as a translucent red band, and as
// a hatched outline from its announcement until it begins.
#include <optional>

#include <opencv2/core.hpp>

#include "render/run_scene.hpp"
#include "render/trajectory_reader.hpp"

namespace intman {

// What a robot is doing, as the video colours it.
enum class DrawnPhase { kProvisional, kCoordinated, kInside };
cv::Scalar PhaseColor(DrawnPhase phase);  // BGR
// A stalled or lagging robot's colour, in place of its phase colour; a
// closure's band (BGR).
cv::Scalar FaultColor(SceneFaultKind kind);

// The network frame [m] -> pixels of the canvas (y up -> y down), fitting
// every lane of the scene below the heads-up strip.
class SceneView {
 public:
  SceneView(const RunScene& scene, cv::Size canvas);
  cv::Point2d ToPixel(Point2 p) const;
  double pixels_per_m() const { return scale_; }
  int hud_height() const { return hud_; }

 private:
  double min_x_ = 0, max_y_ = 0, scale_ = 1, left_ = 0, top_ = 0;
  int hud_ = 0;
};

// A robot as drawn: where, how it is posed, its phase.
struct DrawnRobot {
  int id = 0;
  int lane = 0;  // scene lane id
  PlanePose pose;
  DrawnPhase phase = DrawnPhase::kProvisional;
  Point2 centre;  // of its rectangle [m]
};

class SceneRenderer {
 public:
  // Throws std::invalid_argument for a canvas under 320 x 240.
  SceneRenderer(const RunScene& scene, cv::Size canvas);
  const SceneView& view() const { return view_; }
  // The robots of a step as the frame shows them (poses from the world, or
  // from x on the lane shape where the run has none).
  std::vector<DrawnRobot> Robots(const TrajectoryStep& step) const;
  // Draws the frame of time t showing `step` (the latest step at or before t).
  void Draw(double t, const TrajectoryStep& step, cv::Mat& frame) const;
  // Robots that have left the RoI by t.
  int ExitedBy(double t) const;
  // The stall (over a lag) or lag of a robot in effect at t, if any.
  std::optional<SceneFaultKind> RobotFaultAt(int robot, double t) const;

 private:
  void DrawBackground();
  void DrawLegend();
  // The closures of t: closed stretches filled, announced ones hatched.
  void DrawClosures(double t, cv::Mat& frame) const;
  // The pixels of a stretch's band: its lane's width along its path.
  void FillStretch(const ClosedStretch& stretch, cv::Mat& mask) const;
  const RunScene& scene_;
  SceneView view_;
  cv::Mat background_;
  std::vector<double> exits_;  // sorted t_exit of every robot
};

}  // namespace intman
