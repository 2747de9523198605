#pragma once
// `intman render RUN_DIR -o FILE`: a run directory as a video, or with
// --space-time as a space-time picture (render/render.hpp).
#include <csignal>
#include <filesystem>
#include <functional>
#include <string>

namespace CLI {
class App;
}

namespace intman {

struct RenderCommand {
  CLI::App* app;             // the `render` subcommand: true once parsed
  std::function<int()> run;  // runs it; returns the exit status
};
// `interrupted`: set by the signal handler; polled after every frame, so that
// an interrupt ends the render at once and leaves nothing behind.
RenderCommand AddRenderCommand(CLI::App& app, const volatile std::sig_atomic_t* interrupted);

// `intman run --video FILE`: renders the run directory just written with the
// default options, reporting like `intman render`.
void RenderRunVideo(const std::filesystem::path& run_dir, const std::filesystem::path& video,
                    bool quiet, const volatile std::sig_atomic_t* interrupted);

}  // namespace intman
