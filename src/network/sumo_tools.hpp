#pragma once
// What the network generators (grid_network, junction_variant) share: running
// SUMO's netgenerate and netconvert, numbers as SUMO's plain files hold them,
// and the same bytes for the same spec.
#include <csignal>
#include <filesystem>
#include <string>
#include <vector>

namespace intman {

// Runs one of SUMO's tools (argv[0], found on PATH) in `dir`, its output to
// `dir`/`log`. Throws InputError with the tool's error line when it fails or
// cannot be started, and Interrupted when `interrupted` is set or a SIGINT or
// SIGTERM ended the tool.
void RunSumoTool(const std::vector<std::string>& argv, const std::filesystem::path& dir,
                 const std::string& log, const volatile std::sig_atomic_t* interrupted);

// `v` in millimetres, as the plain files and netconvert's --precision 3 keep
// it ("-0.000" written as "0.000").
std::string PlainNumber(double v);

// Throws InputError("FIELD: must be in [low, high] UNIT, got v") unless
// low <= value <= high (finite).
void CheckSpecRange(const char* field, double value, double low, double high, const char* unit);

// A generated network's plain sources, as text.
struct PlainNetwork {
  std::string nodes, edges, connections;
};

// Writes NAME.nod.xml, NAME.edg.xml, NAME.con.xml and NAME.netccfg (netconvert's
// options: normalization off, no turnarounds, millimetres; `what` says in its
// comment what the network is) into `dir`, and has netconvert build
// NAME.net.xml there (its output to `dir`/`log`). SUMO heads what it writes
// with the date and its options, paths made absolute (the staging
// directory's); that header becomes "built by netconvert from NAME.netccfg",
// so the same sources give the same bytes. Throws as RunSumoTool does.
void BuildWithNetconvert(const std::filesystem::path& dir, const std::string& name,
                         const PlainNetwork& plain, const std::string& what, const std::string& log,
                         const volatile std::sig_atomic_t* interrupted);

}  // namespace intman
