// The renderer (render/render.hpp) on real run directories written by
// `intman run`: frame counts that OpenCV and ffprobe both decode, each robot's
// pixels in its phase colour at the pose the run gives it, the same frames
// from the same run, the space-time picture's occupancy bands, and bad input
// as one-line errors that leave nothing behind.
#include "render/render.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <string>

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
using testing::Slurp;

fs::path WriteRun(const fs::path& dir, const std::string& backend, int duration_s,
                  const std::string& scenario = "sim-2") {
  const fs::path run = dir / ("run_" + backend);
  const auto r = RunCommand(fmt::format(
      "{} run --quiet --backend {} --scenario {} --policy ttr --rate 0.1 --seed 3 --duration "
      "{} --warmup 10 --out {}",
      IntmanExe(), backend, scenario, duration_s, run.string()));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return run;
}

int ProbeFrames(const fs::path& video) {
  const auto r = RunCommand(
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames "
      "-of default=nokey=1:noprint_wrappers=1 " +
      video.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return std::atoi(r.output.c_str());
}

// The phase a row shows, from the row and geometry.json's lane alone.
DrawnPhase ExpectedPhase(const RunScene& scene, const TrajectoryRow& row) {
  if (row.phase == TrajectoryPhase::kProvisional) return DrawnPhase::kProvisional;
  const SceneLane& lane = scene.lanes.at(SceneLaneOf(scene, row.junction, row.lane).value());
  const double length = scene.robots.at(row.robot).length_m;
  return row.x > 0 && row.x - length < lane.intersection_length_m ? DrawnPhase::kInside
                                                                  : DrawnPhase::kCoordinated;
}

double ColourDistance(cv::Vec3b a, cv::Scalar b) {
  return std::sqrt(std::pow(a[0] - b[0], 2) + std::pow(a[1] - b[1], 2) + std::pow(a[2] - b[2], 2));
}

// Every 25th frame of a render of [from, ...]: the pixel at each robot's
// rectangle centre (its pose from the run: SUMO's own, or x on the lane shape)
// is its phase colour, exactly in the PNG frames and nearest among the phase
// colours in the decoded video.
void CheckRobotPixels(const RunScene& scene, const fs::path& video, const fs::path& frames,
                      double from_s, long frame_count, int* checked) {
  const SceneRenderer renderer(scene, {1280, 720});
  cv::VideoCapture cap(video.string());
  ASSERT_TRUE(cap.isOpened());
  TrajectoryReader reader(scene.dir / "trajectories.csv");
  std::map<long, TrajectoryStep> wanted;  // frame -> its step
  TrajectoryStep step;
  while (reader.Next(step)) {
    const double f = (step.t - from_s) * 10.0;  // 10 fps, speed 1
    const long i = std::lround(f);
    if (i >= 0 && i < frame_count && std::abs(f - static_cast<double>(i)) < 1e-6 && i % 25 == 0)
      wanted[i] = step;
  }
  ASSERT_GT(wanted.size(), 5u);
  cv::Mat decoded;
  long frame = 0;
  for (const auto& [i, s] : wanted) {
    while (frame <= i) {
      ASSERT_TRUE(cap.read(decoded)) << "frame " << frame;
      ++frame;
    }
    const cv::Mat png = cv::imread((frames / fmt::format("frame_{:06d}.png", i)).string());
    ASSERT_FALSE(png.empty());
    for (const TrajectoryRow& row : s.robots) {
      const SceneLane& lane = scene.lanes.at(SceneLaneOf(scene, row.junction, row.lane).value());
      const SceneRobot& robot = scene.robots.at(row.robot);
      const PlanePose pose =
          row.pose ? *row.pose
                   : lane.shape.PoseAt(row.x - lane.zone_entry_offset_m, robot.length_m);
      const double h = pose.heading_deg * M_PI / 180.0;
      const Point2 centre{pose.x_m - std::sin(h) * robot.length_m / 2,
                          pose.y_m - std::cos(h) * robot.length_m / 2};
      const cv::Point2d p = renderer.view().ToPixel(centre);
      const int x = static_cast<int>(std::lround(p.x)), y = static_cast<int>(std::lround(p.y));
      const DrawnPhase expected = ExpectedPhase(scene, row);
      const cv::Vec3b exact = png.at<cv::Vec3b>(y, x);
      EXPECT_EQ(ColourDistance(exact, PhaseColor(expected)), 0.0)
          << "frame " << i << " robot " << row.robot << " at (" << x << ", " << y << ")";
      DrawnPhase nearest = DrawnPhase::kProvisional;
      for (const DrawnPhase q : {DrawnPhase::kCoordinated, DrawnPhase::kInside})
        if (ColourDistance(decoded.at<cv::Vec3b>(y, x), PhaseColor(q)) <
            ColourDistance(decoded.at<cv::Vec3b>(y, x), PhaseColor(nearest)))
          nearest = q;
      EXPECT_EQ(nearest, expected) << "video frame " << i << " robot " << row.robot;
      EXPECT_LT(ColourDistance(decoded.at<cv::Vec3b>(y, x), PhaseColor(expected)), 60.0);
      ++*checked;
    }
  }
}

TEST(Render, AKinematicRunRendersEveryFrameWithEachRobotInItsPhaseColour) {
  const fs::path dir = FreshTempDir("render_kinematic");
  const RunScene scene = LoadRunScene(WriteRun(dir, "kinematic", 60));
  const VideoReport r = RenderVideo(scene, dir / "run.mp4", {});
  // Frames at 0, 0.1, ..., the run's end: span x fps + 1.
  EXPECT_EQ(r.frames, std::lround(scene.end_time_s * 10) + 1);
  cv::VideoCapture cap((dir / "run.mp4").string());
  ASSERT_TRUE(cap.isOpened());
  long decoded = 0;
  cv::Mat m;
  while (cap.read(m)) {
    ASSERT_EQ(m.cols, 1280);
    ASSERT_EQ(m.rows, 720);
    ++decoded;
  }
  EXPECT_EQ(decoded, r.frames);
  EXPECT_EQ(ProbeFrames(dir / "run.mp4"), r.frames);
  // The pixels, on PNG frames of a window of the busy part.
  VideoOptions window;
  window.from_s = 30.0;
  window.to_s = 60.0;
  window.frames_dir = dir / "frames";
  const VideoReport w = RenderVideo(scene, dir / "window.mp4", window);
  EXPECT_EQ(w.frames, 301);
  int checked = 0;
  CheckRobotPixels(scene, dir / "window.mp4", window.frames_dir, 30.0, w.frames, &checked);
  EXPECT_GT(checked, 100);
  // MPEG-4, FFmpeg's own encoder: the same frames, decoded alike.
  VideoOptions mpeg4 = window;
  mpeg4.codec = "mpeg4";
  mpeg4.frames_dir = dir / "frames_mpeg4";
  const VideoReport m4 = RenderVideo(scene, dir / "window_mpeg4.mp4", mpeg4);
  EXPECT_EQ(m4.codec, "MPEG-4");
  EXPECT_EQ(ProbeFrames(dir / "window_mpeg4.mp4"), 301);
  checked = 0;
  CheckRobotPixels(scene, dir / "window_mpeg4.mp4", mpeg4.frames_dir, 30.0, m4.frames, &checked);
  EXPECT_GT(checked, 100);
  // The same run renders to the same frames.
  VideoOptions again = window;
  again.frames_dir = dir / "frames_again";
  again.from_s = 40.0;
  again.to_s = 45.0;
  RenderVideo(scene, dir / "again.mp4", again);
  for (int i = 0; i <= 50; i += 10)
    EXPECT_EQ(Slurp(again.frames_dir / fmt::format("frame_{:06d}.png", i)),
              Slurp(window.frames_dir / fmt::format("frame_{:06d}.png", 100 + i)))
        << "frame " << i;
}

TEST(Render, ASumoRunShowsSumosOwnPoses) {
  const fs::path dir = FreshTempDir("render_sumo");
  const RunScene scene = LoadRunScene(WriteRun(dir, "sumo", 40));
  VideoOptions o;
  o.from_s = 20.0;
  o.to_s = 50.0;
  o.frames_dir = dir / "frames";
  const VideoReport r = RenderVideo(scene, dir / "run.mp4", o);
  EXPECT_EQ(ProbeFrames(dir / "run.mp4"), r.frames);
  int checked = 0;
  CheckRobotPixels(scene, dir / "run.mp4", o.frames_dir, 20.0, r.frames, &checked);
  EXPECT_GT(checked, 50);
}

int CountColour(const cv::Mat& img, cv::Scalar c) {
  int n = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) n += ColourDistance(img.at<cv::Vec3b>(y, x), c) == 0.0;
  return n;
}

// A run on the 3 x 3 grid (docs/design.md §18.4): one scene of every
// junction, each robot drawn on its current junction's lane in its phase
// colour, in both worlds; the space-time picture of one junction, which a
// network's run must name.
TEST(Render, ANetworkRunShowsEveryJunctionAndEachRobotOnItsLeg) {
  for (const std::string backend : {"kinematic", "sumo"}) {
    const fs::path dir = FreshTempDir("render_network_" + backend);
    const RunScene scene = LoadRunScene(WriteRun(dir, backend, 60, "grid3x3"));
    EXPECT_EQ(scene.junctions.size(), 9u);
    EXPECT_EQ(scene.lanes.size(), 72u);  // 8 lane paths at each of 9 junctions
    VideoOptions o;
    o.from_s = 30.0;
    o.to_s = 60.0;
    o.frames_dir = dir / "frames";
    const VideoReport r = RenderVideo(scene, dir / "run.mp4", o);
    EXPECT_EQ(ProbeFrames(dir / "run.mp4"), r.frames);
    int checked = 0;
    CheckRobotPixels(scene, dir / "run.mp4", o.frames_dir, 30.0, r.frames, &checked);
    EXPECT_GT(checked, 200) << backend;
  }
  const fs::path dir = FreshTempDir("render_network_space_time");
  const fs::path run = WriteRun(dir, "kinematic", 60, "grid3x3");
  const auto whole = RunCommand(IntmanExe() + " render " + run.string() + " --space-time -o " +
                                (dir / "all.png").string() + " 2>&1");
  EXPECT_EQ(whole.exit_code, 2) << whole.output;
  EXPECT_NE(whole.output.find("--junction (A0, A1"), std::string::npos) << whole.output;
  EXPECT_FALSE(fs::exists(dir / "all.png"));
  const auto unknown =
      RunCommand(IntmanExe() + " render " + run.string() + " --space-time --junction Z9 -o " +
                 (dir / "z.png").string() + " 2>&1");
  EXPECT_EQ(unknown.exit_code, 2) << unknown.output;
  EXPECT_FALSE(fs::exists(dir / "z.png"));
  const RunScene b1 = JunctionScene(LoadRunScene(run), "B1");
  EXPECT_EQ(b1.lanes.size(), 8u);
  RenderSpaceTime(b1, dir / "b1.png", {1600, 900}, false);
  const cv::Mat img = cv::imread((dir / "b1.png").string());
  ASSERT_EQ(img.cols, 1600);
  const cv::Scalar own(80, 80, 230), other(185, 185, 185), breach(200, 0, 200);
  EXPECT_GT(CountColour(img, own), 500);
  EXPECT_GT(CountColour(img, other), 500);
  EXPECT_EQ(CountColour(img, breach), 0);
}

TEST(Render, TheSpaceTimePictureShowsOccupancyAndABreachOfFour) {
  const fs::path dir = FreshTempDir("render_space_time");
  const fs::path run = WriteRun(dir, "kinematic", 60);
  RenderSpaceTime(LoadRunScene(run), dir / "st.png", {1600, 900}, false);
  const cv::Mat img = cv::imread((dir / "st.png").string());
  ASSERT_EQ(img.cols, 1600);
  const cv::Scalar own(80, 80, 230), other(185, 185, 185), breach(200, 0, 200);
  EXPECT_GT(CountColour(img, own), 1000);
  EXPECT_GT(CountColour(img, other), 1000);
  EXPECT_EQ(CountColour(img, breach), 0);  // (4) holds
  // --junction names the one junction of a run on one junction: the same panels.
  const RunScene whole = LoadRunScene(run);
  RenderSpaceTime(JunctionScene(whole, whole.junctions.front().id), dir / "one.png", {1600, 900},
                  false);
  EXPECT_GT(CountColour(cv::imread((dir / "one.png").string()), own), 1000);
  // A copy of the run where one robot sits inside the intersection while a
  // robot of a conflicting lane is in it: the picture shows the breach.
  const fs::path bad = dir / "breach";
  fs::create_directories(bad);
  for (const char* f : {"network.net.xml", "geometry.json", "robots.csv", "summary.json"})
    fs::copy_file(run / f, bad / f);
  const RunScene scene = LoadRunScene(run);
  std::ifstream in(run / "trajectories.csv");
  std::ofstream out(bad / "trajectories.csv");
  std::string line;
  std::getline(in, line);
  out << line << '\n';
  bool injected = false;
  while (std::getline(in, line)) {
    out << line << '\n';
    std::stringstream ss(line);
    std::string t, robot, lane, x;
    std::getline(ss, t, ',');
    std::getline(ss, robot, ',');
    std::getline(ss, lane, ',');
    std::getline(ss, x, ',');
    const SceneLane& l = scene.lanes.at(std::stoi(lane));
    if (!injected && std::stod(x) > 0.5 && std::stod(x) < l.intersection_length_m) {
      // A robot of a conflicting lane, in the middle of its zone at that t.
      const int c = l.conflicts.front();
      int other_robot = 0;
      for (const auto& [id, r] : scene.robots)
        if (r.lane == c) other_robot = id;
      out << fmt::format("{},{},{},{},0,0,coordinated\n", t, other_robot, c,
                         scene.lanes.at(c).intersection_length_m / 2);
      injected = true;
    }
  }
  out.close();
  ASSERT_TRUE(injected);
  RenderSpaceTime(LoadRunScene(bad), dir / "breach.png", {1600, 900}, false);
  EXPECT_GT(CountColour(cv::imread((dir / "breach.png").string()), breach), 0);
}

TEST(Render, BadInputIsAOneLineErrorAndLeavesNothingBehind) {
  const fs::path dir = FreshTempDir("render_bad_input");
  const fs::path run = WriteRun(dir, "kinematic", 30);
  auto cli = [&](const std::string& args) {
    return RunCommand(IntmanExe() + " render " + args + " --quiet");
  };
  struct Case {
    std::string args, message;
  };
  // A truncated trajectories.csv and one without its phase column.
  const fs::path truncated = dir / "truncated", no_phase = dir / "no_phase";
  for (const fs::path& d : {truncated, no_phase}) {
    fs::create_directories(d);
    for (const char* f : {"network.net.xml", "geometry.json", "robots.csv", "summary.json"})
      fs::copy_file(run / f, d / f);
  }
  const std::string rows = Slurp(run / "trajectories.csv");
  std::ofstream(truncated / "trajectories.csv") << rows.substr(0, rows.size() / 2) << ",1e";
  std::ofstream(no_phase / "trajectories.csv") << "t,robot,lane,x,v,u\n1,1,1,-7,1,0\n";
  const std::vector<Case> cases = {
      {(dir / "nowhere").string() + " -o " + (dir / "a.mp4").string(),
       (dir / "nowhere").string() + ": not a run directory"},
      {run.string() + " -o " + (dir / "no_dir" / "a.mp4").string(), "no such directory"},
      {truncated.string() + " -o " + (dir / "t.mp4").string(), "trajectories.csv:"},
      {no_phase.string() + " -o " + (dir / "p.mp4").string(), "missing column \"phase\""},
      {run.string() + " -o " + (dir / "f.mp4").string() + " --fps 0", "--fps 0"},
      {run.string() + " -o " + (dir / "s.mp4").string() + " --size 12x", "--size 12x"},
      {run.string() + " -o " + (dir / "o.mp4").string() + " --size 641x480", "must be even"},
      {run.string() + " -o " + (dir / "v.notavideo").string(), "cannot tell a video container"},
      {run.string() + " -o " + (dir / "c.mp4").string() + " --codec vp9", "--codec"},
  };
  for (const Case& c : cases) {
    const auto r = cli(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << ": " << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << c.args << ": " << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << ": " << r.output;
  }
  // Nothing half-written: no video, no partial file.
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().extension(), "") << e.path();
  // An existing file is not replaced without --overwrite.
  std::ofstream(dir / "mine.mp4") << "not a video of ours";
  const auto r = cli(run.string() + " -o " + (dir / "mine.mp4").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_EQ(Slurp(dir / "mine.mp4"), "not a video of ours");
  EXPECT_EQ(cli(run.string() + " -o " + (dir / "mine.mp4").string() + " --overwrite").exit_code, 0);
  EXPECT_GT(fs::file_size(dir / "mine.mp4"), 1000u);
}

TEST(Render, RunWithVideoRendersTheRunItWrote) {
  const fs::path dir = FreshTempDir("render_run_video");
  const std::string run = fmt::format(
      "{} run --quiet --backend kinematic --scenario sim-2 --rate 0.05 --seed 4 --duration 20 "
      "--warmup 5 --out {} --video {}",
      IntmanExe(), (dir / "run").string(), (dir / "run.mp4").string());
  const auto r = RunCommand(run);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const RunScene scene = LoadRunScene(dir / "run");
  EXPECT_EQ(ProbeFrames(dir / "run.mp4"), std::lround(scene.end_time_s * 10) + 1);
  // An existing file is refused before the run starts.
  fs::remove_all(dir / "run");
  const auto again = RunCommand(run);
  EXPECT_EQ(again.exit_code, 2) << again.output;
  EXPECT_NE(again.output.find("--video " + (dir / "run.mp4").string() + ": exists"),
            std::string::npos)
      << again.output;
  EXPECT_FALSE(fs::exists(dir / "run"));
}

}  // namespace
}  // namespace intman
