#include "render/trajectory_reader.hpp"

#include <fmt/format.h>

#include "render/csv_field.hpp"
#include "util/input_error.hpp"

namespace intman {
namespace {

constexpr unsigned kColumns = 10;

}  // namespace

struct TrajectoryReader::Impl {
  std::filesystem::path file;
  render_csv::Reader<kColumns> in;
  bool has_pose = false;
  bool has_junction = false;   // a network's rows
  bool pending_valid = false;  // a row of the next step, read ahead
  double pending_t = 0.0;
  TrajectoryRow pending;

  explicit Impl(const std::filesystem::path& f) : file(f), in(f.string()) {}

  double Number(const char* column, const char* text) const {
    return render_csv::Number(file, in.get_file_line(), column, text);
  }
  int Integer(const char* column, const char* text) const {
    return render_csv::Integer(file, in.get_file_line(), column, text);
  }

  // Reads one row into `pending`; false at the end of the file.
  bool ReadRow() {
    char* f[kColumns] = {};
    if (!in.read_row(f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[8], f[9])) return false;
    pending_t = Number("t", f[0]);
    pending.robot = Integer("robot", f[1]);
    pending.lane = Integer("lane", f[2]);
    pending.x = Number("x", f[3]);
    pending.v = Number("v", f[4]);
    const std::string_view phase = f[5] ? f[5] : "";
    if (phase == "coordinated")
      pending.phase = TrajectoryPhase::kCoordinated;
    else if (phase == "provisional")
      pending.phase = TrajectoryPhase::kProvisional;
    else
      throw InputError(
          fmt::format("{}:{}: phase \"{}\": must be \"provisional\" or \"coordinated\"",
                      file.string(), in.get_file_line(), f[5] ? f[5] : ""));
    pending.pose.reset();
    if (has_pose && f[6] && *f[6] != '\0')
      pending.pose = PlanePose{Number("pos_x", f[6]), Number("pos_y", f[7]), Number("angle", f[8])};
    if (has_junction) {
      if (f[9] == nullptr || *f[9] == '\0')
        throw InputError(fmt::format("{}:{}: junction: empty", file.string(), in.get_file_line()));
      if (pending.junction != f[9]) pending.junction = f[9];
    }
    return true;
  }
};

TrajectoryReader::TrajectoryReader(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    throw InputError(fmt::format("{}: missing (no such file)", file.string()));
  try {
    impl_ = std::make_unique<Impl>(file);
    impl_->in.read_header(io::ignore_extra_column | io::ignore_missing_column, "t", "robot", "lane",
                          "x", "v", "phase", "pos_x", "pos_y", "angle", "junction");
    for (const char* c : {"t", "robot", "lane", "x", "v", "phase"})
      if (!impl_->in.has_column(c))
        throw InputError(fmt::format("{}: missing column \"{}\" in the header", file.string(), c));
    impl_->has_pose = impl_->in.has_column("pos_x") && impl_->in.has_column("pos_y") &&
                      impl_->in.has_column("angle");
    impl_->has_junction = impl_->in.has_column("junction");
    impl_->pending_valid = impl_->ReadRow();
  } catch (const io::error::base& e) {
    throw render_csv::CsvError(file, e);
  }
}

TrajectoryReader::~TrajectoryReader() = default;

bool TrajectoryReader::Next(TrajectoryStep& step) {
  step.robots.clear();
  if (!impl_->pending_valid) return false;
  step.t = impl_->pending_t;
  try {
    while (impl_->pending_valid && impl_->pending_t == step.t) {
      step.robots.push_back(impl_->pending);
      impl_->pending_valid = impl_->ReadRow();
      if (impl_->pending_valid && impl_->pending_t < step.t)
        throw InputError(fmt::format("{}:{}: t goes back from {} to {} s", impl_->file.string(),
                                     impl_->in.get_file_line(), step.t, impl_->pending_t));
    }
  } catch (const io::error::base& e) {
    throw render_csv::CsvError(impl_->file, e);
  }
  return true;
}

}  // namespace intman
