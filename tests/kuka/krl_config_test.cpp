// The robot-side files we ship (plugins/robot/krl) agree with the PC-side defaults: the RSI
// Ethernet config, the RSI context, the KRL programs and the EKI channel config.
#include <gtest/gtest.h>

#include <string>

#include "topspin/kuka/eki_protocol.h"
#include "topspin/kuka/kuka_sim.h"
#include "topspin/kuka/rsi_client.h"
#include "topspin/kuka/rsi_config.h"
#include "topspin/kuka/xml.h"

using namespace topspin::kuka;

namespace {

std::string krl(const std::string& name) { return read_text_file(std::string(TOPSPIN_SOURCE_DIR) + "/plugins/robot/krl/" + name); }

TEST(KrlConfig, RsiEthernetConfigMatchesTheClientDefaults) {
  RsiEthernetConfig cfg;
  RsiConfigResult r = parse_rsi_ethernet_config(krl("TopspinRsiEthernet.xml"), cfg);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(cfg.port, RsiClientOptions{}.listen_port);
  EXPECT_EQ(cfg.sen_type, "ImFree");
  EXPECT_FALSE(cfg.only_send);
  ASSERT_EQ(cfg.receive.size(), 6u);
  EXPECT_TRUE(cfg.receive[0].hold_on);
  const auto mode = parse_rsi_on_mode(krl("TopspinRsi.src"));
  ASSERT_TRUE(mode.has_value());
  EXPECT_EQ(*mode, CorrectionMode::kAbsolute);
  RsiProtocolOptions opt;
  opt.correction_tag = "X";  // overwritten from the file
  r = protocol_options_from(cfg, *mode, opt);
  ASSERT_TRUE(r.ok) << r.message;
  const RsiProtocolOptions def;
  EXPECT_EQ(opt.sen_type, def.sen_type);
  EXPECT_EQ(opt.correction_tag, def.correction_tag);
  EXPECT_EQ(opt.correction_space, def.correction_space);
  EXPECT_EQ(opt.correction_mode, def.correction_mode);
  EXPECT_EQ(opt.required_rob_elements, def.required_rob_elements);
}

TEST(KrlConfig, RsiContextMatchesTheSimulatorAndGuardDefaults) {
  RsiContextConfig ctx;
  RsiConfigResult r = parse_rsi_context(krl("TopspinRsi.rsi.xml"), ctx);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(ctx.ethernet_config_file, "TopspinRsiEthernet.xml");
  const RsiSimOptions sim;
  EXPECT_EQ(ctx.timeout_packets, sim.timeout_packets);
  EXPECT_EQ(ctx.precision, RsiProtocolOptions{}.precision);
  ASSERT_TRUE(ctx.has_axiscorr);
  ASSERT_TRUE(ctx.has_axiscorrmon);
  const SetpointGuardOptions guard;
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(ctx.axiscorr_lower_deg[i], sim.axiscorr_lower_deg[i]);
    EXPECT_EQ(ctx.axiscorr_upper_deg[i], sim.axiscorr_upper_deg[i]);
    EXPECT_EQ(ctx.axiscorrmon_max_deg[i], sim.axiscorrmon_max_deg[i]);
    EXPECT_NEAR(guard.max_total_correction_rad[static_cast<int>(i)] * kDegPerRad, ctx.axiscorrmon_max_deg[i], 1e-9);
  }
}

TEST(KrlConfig, KrlReadyPoseIsTheSimulatorStartPose) {
  const std::string src = krl("TopspinRsi.src");
  EXPECT_NE(src.find("PTP {A1 0, A2 -90, A3 90, A4 0, A5 45, A6 0}"), std::string::npos);
  const JointVector q = KrC4SimulatorOptions::default_start_pose() * kDegPerRad;
  EXPECT_NEAR(q[1], -90, 1e-12);
  EXPECT_NEAR(q[4], 45, 1e-12);
  EXPECT_NE(krl("TopspinEkiDriver.src").find("$APO.CPTP = 100"), std::string::npos);
}

TEST(KrlConfig, EkiChannelConfigIsWellFormedAndMatchesTheProtocol) {
  xml::XmlDocument d;
  ASSERT_TRUE(d.parse(krl("TopspinEki.xml"), xml::XmlLimits::for_files())) << d.error();
  const int root = d.root();
  EXPECT_EQ(d.element(root).name, "ETHERNETKRL");
  const int internal = d.child(d.child(root, "CONFIGURATION"), "INTERNAL");
  ASSERT_GE(internal, 0);
  EXPECT_EQ(d.element(d.child(internal, "PORT")).text, std::to_string(EkiSimOptions{}.port));
  EXPECT_EQ(d.element(d.child(internal, "PROTOCOL")).text, "TCP");
  EXPECT_EQ(d.element(d.child(d.child(d.child(root, "CONFIGURATION"), "EXTERNAL"), "TYPE")).text, "Client");
  const int xml_recv = d.child(d.child(root, "RECEIVE"), "XML");
  ASSERT_GE(xml_recv, 0);
  EXPECT_EQ(d.attribute(d.element(xml_recv).first_child, "Tag").value(), "TopspinCmd/D");
  EXPECT_EQ(d.attribute(d.element(xml_recv).first_child, "Type").value(), "REAL");
  // The server reads one command per EKI_GetRealArray of kEkiCommandValues numbers.
  const std::string server = krl("TopspinEkiServer.src");
  EXPECT_NE(server.find("EKI_GetRealArray(\"TopspinEki\", \"TopspinCmd/D\""), std::string::npos);
  EXPECT_NE(server.find("ret.Buff / 30"), std::string::npos);
  EXPECT_EQ(kEkiCommandValues, 30);
  // Other shipped XML files parse too.
  for (const char* f : {"TopspinRsiEthernet.xml", "TopspinRsi.rsi.xml"}) {
    EXPECT_TRUE(d.parse(krl(f), xml::XmlLimits::for_files())) << f << ": " << d.error();
  }
}

TEST(KrlConfig, ConfigParsersReportBrokenFiles) {
  RsiEthernetConfig cfg;
  EXPECT_FALSE(parse_rsi_ethernet_config("<ROOT><CONFIG><IP_NUMBER>1.2.3.4</IP_NUMBER></CONFIG></ROOT>", cfg).ok);
  RsiConfigResult r = parse_rsi_ethernet_config(
      "<ROOT><CONFIG><IP_NUMBER>1.2.3.4</IP_NUMBER><PORT>70000</PORT><SENTYPE>X</SENTYPE></CONFIG></ROOT>", cfg);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("PORT"), std::string::npos);
  ASSERT_TRUE(parse_rsi_ethernet_config(
                  "<ROOT><CONFIG><IP_NUMBER>1.2.3.4</IP_NUMBER><PORT>49152</PORT><SENTYPE>X</SENTYPE></CONFIG>"
                  "<SEND><ELEMENTS><ELEMENT TAG=\"DEF_ASPos\"/></ELEMENTS></SEND>"
                  "<RECEIVE><ELEMENTS><ELEMENT TAG=\"RKorr.X\" TYPE=\"DOUBLE\"/><ELEMENT TAG=\"RKorr.Y\" TYPE=\"DOUBLE\"/>"
                  "<ELEMENT TAG=\"RKorr.Z\" TYPE=\"DOUBLE\"/><ELEMENT TAG=\"RKorr.A\" TYPE=\"DOUBLE\"/>"
                  "<ELEMENT TAG=\"RKorr.B\" TYPE=\"DOUBLE\"/><ELEMENT TAG=\"RKorr.C\" TYPE=\"DOUBLE\"/></ELEMENTS></RECEIVE></ROOT>",
                  cfg)
                  .ok);
  RsiProtocolOptions opt;
  ASSERT_TRUE(protocol_options_from(cfg, CorrectionMode::kRelative, opt).ok);
  EXPECT_EQ(opt.correction_tag, "RKorr");
  EXPECT_EQ(opt.correction_space, CorrectionSpace::kCartesian);
  EXPECT_EQ(opt.required_rob_elements, static_cast<unsigned>(kRobASPos | kRobIpoc));
  // A config that sends AIPos but no ASPos is usable (the client starts from AIPos); one with
  // neither is not.
  RsiEthernetConfig no_aspos = cfg;
  no_aspos.send_tags = {"DEF_AIPos", "DEF_Delay"};
  RsiProtocolOptions opt2;
  ASSERT_TRUE(protocol_options_from(no_aspos, CorrectionMode::kRelative, opt2).ok);
  EXPECT_EQ(opt2.required_rob_elements, static_cast<unsigned>(kRobAIPos | kRobDelay | kRobIpoc));
  no_aspos.send_tags = {"DEF_Delay"};
  r = protocol_options_from(no_aspos, CorrectionMode::kRelative, opt2);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("DEF_ASPos or DEF_AIPos"), std::string::npos) << r.message;
  cfg.receive.pop_back();
  r = protocol_options_from(cfg, CorrectionMode::kRelative, opt);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("six DOUBLE"), std::string::npos);
  RsiContextConfig ctx;
  r = parse_rsi_context("<RSIObjects><RSIObject ObjType=\"AXISCORRMON\"><Parameters/></RSIObject></RSIObjects>", ctx);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("MaxA1"), std::string::npos) << r.message;
  EXPECT_EQ(parse_rsi_on_mode("ret = RSI_ON()  ; relative by default"), CorrectionMode::kRelative);
  EXPECT_EQ(parse_rsi_on_mode("; RSI_ON(#ABSOLUTE) commented out"), std::nullopt);
  EXPECT_EQ(parse_rsi_on_mode("ret = rsi_on( #absolute )"), CorrectionMode::kAbsolute);
  EXPECT_THROW(read_text_file("/nonexistent/file.xml"), std::runtime_error);
}

}  // namespace
