#pragma once
// The directories intman compare (and optgap) work in beside their outputs,
// made and removed so that nothing the program did not write is ever
// removed: a user's file left in one of them stays where it is.
#include <filesystem>
#include <string>

namespace intman {

// A new empty directory PARENT/.NAME-XXXXXX (mkdtemp: its name is this
// process's alone, so removing it whole removes only what it wrote there).
// Throws InputError naming PARENT when it cannot be made.
std::filesystem::path MakeHiddenDirectory(const std::filesystem::path& parent,
                                          const std::string& name);

// Removes from `runs` (a comparison's .runs) what its workers write there and
// a killed comparison leaves behind: in each worker directory w<K>, the run
// directories stream<N> (marked outputs of intman run holding only their own
// files) and the staging directories .stream<N>.partial-XXXXXX of runs cut
// short; then each worker directory and `runs` itself when that left them
// empty. Anything else (a user's file) is kept, with the directories that
// hold it.
void RemoveRunLeftovers(const std::filesystem::path& runs);

}  // namespace intman
