#pragma once
// What the network tests compare a loaded junction with: its conflict table,
// the paper's warehouse table (docs/design.md §2.4), and SUMO's own foe
// relation read from the .net.xml.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <pugixml.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "intman/geometry.hpp"

namespace intman::testing {

using ConflictMap = std::map<int, std::set<int>>;

inline ConflictMap Conflicts(const Geometry& g) {
  ConflictMap m;
  for (const auto& l : g.lanes()) m[l.id] = {l.conflicts.begin(), l.conflicts.end()};
  return m;
}

// docs/design.md §2.4, the paper's (and reference code's) conflict table.
inline const ConflictMap kWarehouseConflicts = {
    {1, {3, 6, 7, 8}}, {2, {3, 4, 5, 8}}, {3, {1, 2, 5, 8}}, {4, {2, 5, 6, 7}},
    {5, {2, 3, 4, 7}}, {6, {1, 4, 7, 8}}, {7, {1, 4, 5, 6}}, {8, {1, 2, 3, 6}}};

// SUMO's own foe relation at the junction: link k is the k-th connection in
// the order of the junction's incLanes; with one connection per incoming lane
// that is incLanes[k]. In <request index="i" foes="...">, the last character
// is link 0, so link j is a foe of link i iff foes[n - 1 - j] == '1'.
inline ConflictMap SumoFoes(const std::filesystem::path& net_file, const std::string& junction_id,
                            const Geometry& g) {
  pugi::xml_document doc;
  EXPECT_TRUE(doc.load_file(net_file.c_str()));
  const pugi::xml_node j =
      doc.child("net").find_child_by_attribute("junction", "id", junction_id.c_str());
  std::vector<std::string> inc;
  std::istringstream ss(j.attribute("incLanes").value());
  for (std::string s; ss >> s;) inc.push_back(s);
  std::map<std::string, int> lane_of;
  for (const auto& l : g.lanes()) lane_of[l.incoming_lane] = l.id;
  ConflictMap foes;
  for (const pugi::xml_node r : j.children("request")) {
    const size_t i = r.attribute("index").as_uint();
    const std::string bits = r.attribute("foes").value();
    EXPECT_EQ(bits.size(), inc.size());
    std::set<int>& row = foes[lane_of.at(inc.at(i))];
    for (size_t k = 0; k < bits.size(); ++k)
      if (bits[bits.size() - 1 - k] == '1') row.insert(lane_of.at(inc.at(k)));
  }
  return foes;
}

}  // namespace intman::testing
