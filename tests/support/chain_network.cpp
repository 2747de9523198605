#include "chain_network.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "run_helpers.hpp"

namespace intman::testing {

std::filesystem::path TwoJunctionChain(bool two_lane_link) {
  const std::filesystem::path dir = FreshTempDir("two_junction_chain");
  std::ofstream(dir / "x.nod.xml") << R"(<nodes>
  <node id="A" x="0" y="0" type="priority"/>
  <node id="B" x="30" y="0" type="priority"/>
  <node id="w" x="-15" y="0"/>
  <node id="e" x="45" y="0"/>
  <node id="na" x="0" y="15"/>
  <node id="sa" x="0" y="-15"/>
  <node id="nb" x="30" y="15"/>
  <node id="sb" x="30" y="-15"/>
</nodes>
)";
  std::string edges = "<edges>\n";
  for (const char* e : {"wa w A", "ab A B", "be B e", "na na A", "as A sa", "nb nb B", "bs B sb"}) {
    const std::string s(e);
    const size_t p1 = s.find(' '), p2 = s.rfind(' ');
    const std::string id = s.substr(0, p1);
    const char* lanes = two_lane_link && id == "ab" ? "2" : "1";
    edges += "  <edge id=\"" + id + "\" from=\"" + s.substr(p1 + 1, p2 - p1 - 1) + "\" to=\"" +
             s.substr(p2 + 1) + "\" numLanes=\"" + lanes + "\" width=\"0.7\" speed=\"1.5\"/>\n";
  }
  std::ofstream(dir / "x.edg.xml") << edges << "</edges>\n";
  const std::string link = two_lane_link
                               ? R"(  <connection from="wa" to="ab" fromLane="0" toLane="0"/>
  <connection from="ab" to="be" fromLane="0" toLane="0"/>
  <connection from="ab" to="bs" fromLane="1" toLane="0"/>
)"
                               : R"(  <connection from="wa" to="ab"/>
  <connection from="ab" to="be"/>
)";
  std::ofstream(dir / "x.con.xml") << "<connections>\n"
                                   << link << R"(  <connection from="na" to="as"/>
  <connection from="nb" to="bs"/>
</connections>
)";
  const std::filesystem::path net = dir / "chain.net.xml";
  const CommandResult r = RunCommand(
      std::string(INTMAN_NETCONVERT) +
      " --xml-validation never --offset.disable-normalization --precision 3 --no-turnarounds -n " +
      (dir / "x.nod.xml").string() + " -e " + (dir / "x.edg.xml").string() + " -x " +
      (dir / "x.con.xml").string() + " -o " + net.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return net;
}

std::filesystem::path HandDrawnNetwork() {
  const std::filesystem::path dir = FreshTempDir("hand_drawn_network");
  const std::filesystem::path data = SourceDir() / "tests" / "data" / "hand_network";
  const std::filesystem::path net = dir / "hand.net.xml";
  const CommandResult r = RunCommand(
      std::string(INTMAN_NETCONVERT) +
      " --xml-validation never --offset.disable-normalization --precision 3 --no-turnarounds -n " +
      (data / "hand.nod.xml").string() + " -e " + (data / "hand.edg.xml").string() + " -x " +
      (data / "hand.con.xml").string() + " -o " + net.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return net;
}

}  // namespace intman::testing
