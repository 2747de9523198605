// The renderer draws a run's faults (faults.csv, docs/design.md §17.3): a
// closed stretch as a red band while it is closed and a hatched outline from
// its announcement, a stalled or lagging robot in a colour of its own; and
// `intman render --still` writes the video's frame of one time as a PNG.
// The runs are real (`intman run`), their faults.csv written here, so that
// each fault is where and when the test wants it.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <string>

#include "render/render.hpp"
#include "render/run_scene.hpp"
#include "render/scene_renderer.hpp"
#include "render/trajectory_reader.hpp"
#include "run_helpers.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

namespace fs = std::filesystem;
using testing::FreshTempDir;
using testing::IntmanExe;
using testing::RunCommand;

const cv::Size kCanvas(1280, 720);

fs::path WriteRun(const fs::path& dir) {
  const fs::path run = dir / "run";
  const auto r = RunCommand(fmt::format(
      "{} run --quiet --backend kinematic --scenario sim-2 --policy ttr --rate 0.1 --seed 3 "
      "--duration 40 --warmup 10 --out {}",
      IntmanExe(), run.string()));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return run;
}

void WriteFaults(const fs::path& run, const std::string& csv) {
  std::ofstream(run / "faults.csv") << csv;
}

bool RedDominant(cv::Vec3b bgr) { return bgr[2] > bgr[1] + 60 && bgr[2] > bgr[0] + 60; }

// Pixels along lane 3's centre within its padded zone, controller x in (0, w).
std::vector<cv::Point> ZoneCentre(const RunScene& scene, const SceneRenderer& renderer) {
  const SceneLane& lane = scene.lanes.at(3);
  std::vector<cv::Point> out;
  for (double x = 0.2; x < lane.intersection_length_m - 0.1; x += 0.2) {
    const cv::Point2d p = renderer.view().ToPixel(lane.shape.At(x - lane.zone_entry_offset_m).p);
    out.emplace_back(cvRound(p.x), cvRound(p.y));
  }
  return out;
}

int CountRed(const cv::Mat& frame, const cv::Rect& box) {
  int n = 0;
  for (int y = box.y; y < box.y + box.height; ++y)
    for (int x = box.x; x < box.x + box.width; ++x) n += RedDominant(frame.at<cv::Vec3b>(y, x));
  return n;
}

TEST(RenderFaults, FaultsCsvIsReadByColumnNameWithExtraColumnsAndBlanks) {
  const fs::path run = WriteRun(FreshTempDir("run"));
  WriteFaults(run,
              "kind,fault,t_detected,robot,lane,region,t_begin,t_end,t_known,announced,fraction,"
              "origin\n"
              "stall,1,12.5,4,1,,12,,,0,1,f.toml faults[0]\n"
              "closure,2,,,,3:0:2.8 5:-1:0.5,20,40,15,1,1,f.toml faults[1]\n"
              "lag,3,,,2,,,,,0,0.5,f.toml faults[2]\n");
  const RunScene scene = LoadRunScene(run);
  ASSERT_EQ(scene.faults.size(), 3u);
  const SceneFault& stall = scene.faults[0];
  EXPECT_EQ(stall.kind, SceneFaultKind::kStall);
  EXPECT_EQ(stall.robot, 4);
  EXPECT_EQ(stall.t_begin, 12.0);
  EXPECT_FALSE(stall.t_end);  // for good
  EXPECT_TRUE(stall.ActiveAt(1e6));
  const SceneFault& closure = scene.faults[1];
  EXPECT_EQ(closure.id, 2);
  ASSERT_EQ(closure.region.size(), 2u);
  EXPECT_EQ(closure.region[1].lane, 5);
  EXPECT_EQ(closure.region[1].from_m, -1.0);
  EXPECT_EQ(closure.region[1].to_m, 0.5);
  EXPECT_TRUE(closure.AnnouncedAt(15.0));
  EXPECT_FALSE(closure.AnnouncedAt(20.0));
  EXPECT_TRUE(closure.ActiveAt(20.0));
  EXPECT_FALSE(closure.ActiveAt(40.0));          // [t_begin, t_end)
  EXPECT_FALSE(scene.faults[2].ActiveAt(30.0));  // never began
  EXPECT_FALSE(scene.faults[2].robot);
}

TEST(RenderFaults, BadFaultsCsvIsAOneLineErrorNamingTheFileAndLine) {
  const fs::path run = WriteRun(FreshTempDir("run"));
  const std::string header = "fault,kind,robot,lane,region,t_begin,t_end,t_known,announced\n";
  for (const auto& [row, expected] :
       {std::pair{"1,closure,,,3:0,20,40,,0\n", "faults.csv:2: region 3:0: a stretch is "},
        std::pair{"1,closure,,,99:0:1,20,40,,0\n", "lane 99 is not in geometry.json"},
        std::pair{"1,closure,,,3:2:1,20,40,,0\n", "FROM must not exceed TO"},
        std::pair{"1,storm,,,,20,40,,0\n", "kind storm: must be stall, lag or closure"},
        std::pair{"1,stall,x,,,20,40,,0\n", "faults.csv:2"}}) {
    WriteFaults(run, header + row);
    try {
      LoadRunScene(run);
      ADD_FAILURE() << "no error for " << row;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    }
  }
  WriteFaults(run, "fault,kind,robot\n1,stall,3\n");
  EXPECT_THROW(LoadRunScene(run), InputError);  // columns missing
}

TEST(RenderFaults, AClosureIsARedBandWhileClosedAndAnOutlineOnceAnnounced) {
  const fs::path run = WriteRun(FreshTempDir("run"));
  WriteFaults(run,
              "fault,kind,robot,lane,region,t_begin,t_end,t_known,announced,fraction,origin\n"
              "1,closure,,,3:0:2.8,20,30,15,1,1,f.toml faults[0]\n");
  const RunScene scene = LoadRunScene(run);
  const SceneRenderer renderer(scene, kCanvas);
  const std::vector<cv::Point> centre = ZoneCentre(scene, renderer);
  ASSERT_GT(centre.size(), 8u);
  const cv::Rect box = cv::boundingRect(centre) + cv::Size(1, 1);
  const cv::Rect around(box.x - 20, box.y - 20, box.width + 40, box.height + 40);
  const TrajectoryStep empty;  // no robot on the band
  cv::Mat frame;
  std::map<double, int> red;  // red pixels about the band, by time
  for (const double t : {10.0, 14.9, 15.0, 17.0, 20.0, 25.0, 29.9, 30.0, 35.0}) {
    renderer.Draw(t, empty, frame);
    red[t] = CountRed(frame, around);
    int on_centre = 0;
    for (const cv::Point& p : centre) on_centre += RedDominant(frame.at<cv::Vec3b>(p));
    const int n = static_cast<int>(centre.size());
    if (t >= 20.0 && t < 30.0)
      EXPECT_EQ(on_centre, n) << ::testing::Message() << "closed, t = " << t;
    else if (t >= 15.0 && t < 20.0)  // hatched: a line here and there
      EXPECT_LT(on_centre, n / 2) << ::testing::Message() << "announced, t = " << t;
    else
      EXPECT_EQ(on_centre, 0) << ::testing::Message() << "t = " << t;
  }
  for (const double t : {10.0, 14.9, 30.0, 35.0}) EXPECT_EQ(red[t], 0) << "t = " << t;
  // Announced: an outline and hatching, far fewer red pixels than the band.
  for (const double t : {15.0, 17.0}) {
    EXPECT_GT(red[t], 50) << "t = " << t;
    EXPECT_LT(red[t], red[25.0] / 2) << "t = " << t;
  }
  EXPECT_GT(red[20.0], 500);
}

// A step with robots of three lanes, their rectangles' centres on the canvas.
TrajectoryStep StepWithThreeLanes(const RunScene& scene, std::vector<DrawnRobot>& picked,
                                  const SceneRenderer& renderer) {
  TrajectoryReader reader(scene.dir / "trajectories.csv");
  TrajectoryStep step;
  while (reader.Next(step)) {
    if (step.t < 20.0) continue;
    picked.clear();
    std::set<int> lanes;
    for (const DrawnRobot& d : renderer.Robots(step)) {
      const int lane = scene.robots.at(d.id).lane;
      if (picked.size() < 3 && lanes.insert(lane).second) picked.push_back(d);
    }
    if (picked.size() == 3) return step;
  }
  ADD_FAILURE() << "no step with robots of three lanes";
  return step;
}

TEST(RenderFaults, AStalledAndALaggingRobotHaveTheirOwnColourWhileTheFaultLasts) {
  const fs::path run = WriteRun(FreshTempDir("run"));
  RunScene scene = LoadRunScene(run);
  std::vector<DrawnRobot> r;
  const TrajectoryStep step = StepWithThreeLanes(scene, r, SceneRenderer(scene, kCanvas));
  ASSERT_EQ(r.size(), 3u);
  const double t = step.t;
  WriteFaults(run,
              fmt::format("fault,kind,robot,lane,region,t_begin,t_end,t_known,announced,fraction,"
                          "origin\n1,stall,{},,,{},{},,0,1,o\n2,lag,{},,,{},,,0,0.5,o\n",
                          r[0].id, t - 1.0, t + 5.0, r[1].id, t - 1.0));
  scene = LoadRunScene(run);
  const SceneRenderer renderer(scene, kCanvas);
  auto pixel = [&](const cv::Mat& frame, const DrawnRobot& d) {
    const cv::Point2d p = renderer.view().ToPixel(d.centre);
    const cv::Vec3b c = frame.at<cv::Vec3b>(cvRound(p.y), cvRound(p.x));
    return cv::Scalar(c[0], c[1], c[2]);
  };
  cv::Mat frame;
  renderer.Draw(t, step, frame);
  EXPECT_EQ(pixel(frame, r[0]), FaultColor(SceneFaultKind::kStall));
  EXPECT_NE(FaultColor(SceneFaultKind::kStall), PhaseColor(r[0].phase));
  EXPECT_EQ(pixel(frame, r[1]), FaultColor(SceneFaultKind::kLag));
  EXPECT_EQ(pixel(frame, r[2]), PhaseColor(r[2].phase));  // unfaulted
  EXPECT_NE(pixel(frame, r[0]), pixel(frame, r[2]));
  // Before the faults began, the phase colours.
  renderer.Draw(t - 1.5, step, frame);
  for (const DrawnRobot& d : r) EXPECT_EQ(pixel(frame, d), PhaseColor(d.phase)) << d.id;
}

TEST(RenderFaults, StillWritesTheVideosFrameOfThatTime) {
  const fs::path dir = FreshTempDir("still");
  const fs::path run = WriteRun(dir);
  WriteFaults(run,
              "fault,kind,robot,lane,region,t_begin,t_end,t_known,announced,fraction,origin\n"
              "1,closure,,,3:0:2.8,20,30,15,1,1,o\n");
  const std::string still = (dir / "still.png").string();
  auto r =
      RunCommand(fmt::format("{} render {} --still 25.3 -o {}", IntmanExe(), run.string(), still));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = RunCommand(fmt::format("{} render {} --from 25.3 --to 25.4 --frames {} -o {} --quiet",
                             IntmanExe(), run.string(), (dir / "frames").string(),
                             (dir / "v.mp4").string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const cv::Mat a = cv::imread(still), b = cv::imread((dir / "frames/frame_000000.png").string());
  ASSERT_FALSE(a.empty());
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  r = RunCommand(fmt::format("{} render {} --still 1e9 -o {}", IntmanExe(), run.string(),
                             (dir / "late.png").string()));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--still 1000000000: after the run's end"), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir / "late.png"));
}

// Checked before the run directory is read (this one does not exist).
TEST(RenderFaults, StillsBadOptionsAreOneLineErrors) {
  const fs::path dir = FreshTempDir("still");
  for (const auto& [args, expected] :
       {std::pair{"--still 5 -o s.mp4", "a still is a PNG"},
        std::pair{"--still -1 -o s.png", "--still -1: must be a time >= 0"},
        std::pair{"--still 5 --fps 5 -o s.png", "--fps: only for a video, not with --still"},
        std::pair{"--still 5 --space-time -o s.png", "--still: not with --space-time"}}) {
    const auto r =
        RunCommand(fmt::format("cd {} && {} render no-run {}", dir.string(), IntmanExe(), args));
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_NE(r.output.find(expected), std::string::npos) << args << ": " << r.output;
    EXPECT_FALSE(fs::exists(dir / "s.png")) << args;
  }
}

}  // namespace
}  // namespace intman
