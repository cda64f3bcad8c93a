// Controller-side RSI configuration readers; see rsi_config.h.
#include "topspin/kuka/rsi_config.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "wire_format.h"

namespace topspin::kuka {
namespace {

RsiConfigResult fail(std::string m) { return RsiConfigResult{false, std::move(m)}; }

std::string upper(std::string_view s) {
  std::string u(s);
  for (char& c : u) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return u;
}

// Finds a child by name, case-insensitively (KUKA files mix RSIObject/RsiObject, ObjType
// values ETHERNET/Ethernet).
int child_ci(const xml::XmlDocument& d, int parent, std::string_view name) {
  if (parent < 0) return -1;
  const std::string want = upper(name);
  for (int c = d.element(parent).first_child; c >= 0; c = d.element(c).next_sibling) {
    if (upper(d.element(c).name) == want) return c;
  }
  return -1;
}

std::optional<std::string_view> attr_ci(const xml::XmlDocument& d, int e, std::string_view name) {
  const std::string want = upper(name);
  for (const xml::XmlAttribute& a : d.attributes(e)) {
    if (upper(a.name) == want) return a.value;
  }
  return std::nullopt;
}

}  // namespace

RsiConfigResult parse_rsi_ethernet_config(std::string_view text, RsiEthernetConfig& out) {
  xml::XmlDocument d;
  if (!d.parse(text, xml::XmlLimits::for_files())) return fail("RSI Ethernet config: " + d.error());
  const int root = d.root();
  if (upper(d.element(root).name) != "ROOT") return fail("RSI Ethernet config: root element must be <ROOT>");
  const int config = child_ci(d, root, "CONFIG");
  if (config < 0) return fail("RSI Ethernet config: missing <CONFIG>");
  out = RsiEthernetConfig{};
  auto text_of = [&](std::string_view name) -> std::optional<std::string_view> {
    const int e = child_ci(d, config, name);
    if (e < 0) return std::nullopt;
    return d.element(e).text;
  };
  if (auto ip = text_of("IP_NUMBER")) out.ip_number = std::string(*ip);
  else return fail("RSI Ethernet config: missing <CONFIG><IP_NUMBER>");
  std::uint64_t port = 0;
  auto p = text_of("PORT");
  if (!p || !detail::parse_uint64(*p, port) || port == 0 || port > 65535) return fail("RSI Ethernet config: <PORT> must be 1..65535");
  out.port = static_cast<std::uint16_t>(port);
  if (auto st = text_of("SENTYPE")) out.sen_type = std::string(*st);
  if (out.sen_type.empty()) return fail("RSI Ethernet config: missing <SENTYPE>");
  if (auto os = text_of("ONLYSEND")) {
    const std::string v = upper(*os);
    if (v != "TRUE" && v != "FALSE") return fail("RSI Ethernet config: <ONLYSEND> must be TRUE or FALSE");
    out.only_send = v == "TRUE";
  }
  auto elements = [&](std::string_view section) -> int { return child_ci(d, child_ci(d, root, section), "ELEMENTS"); };
  const int send = elements("SEND");
  if (send >= 0) {
    for (int e = d.element(send).first_child; e >= 0; e = d.element(e).next_sibling) {
      auto tag = attr_ci(d, e, "TAG");
      if (!tag) return fail("RSI Ethernet config: a SEND <ELEMENT> has no TAG");
      out.send_tags.emplace_back(*tag);
    }
  }
  const int recv = elements("RECEIVE");
  if (recv >= 0) {
    for (int e = d.element(recv).first_child; e >= 0; e = d.element(e).next_sibling) {
      RsiReceiveElement r;
      auto tag = attr_ci(d, e, "TAG");
      if (!tag) return fail("RSI Ethernet config: a RECEIVE <ELEMENT> has no TAG");
      r.tag = std::string(*tag);
      if (auto t = attr_ci(d, e, "TYPE")) r.type = upper(*t);
      if (auto i = attr_ci(d, e, "INDX")) r.index = std::string(*i);
      if (auto h = attr_ci(d, e, "HOLDON")) r.hold_on = *h == "1";
      out.receive.push_back(std::move(r));
    }
  }
  return {};
}

RsiConfigResult parse_rsi_context(std::string_view text, RsiContextConfig& out) {
  xml::XmlDocument d;
  if (!d.parse(text, xml::XmlLimits::for_files())) return fail("RSI context: " + d.error());
  out = RsiContextConfig{};
  // RSI 3.x: <RSIObjects><RSIObject ObjType=...>; RSI 4.x: <RsiContext><RsiObjects><RsiObject>.
  int objects = d.root();
  if (upper(d.element(objects).name) == "RSICONTEXT") objects = child_ci(d, objects, "RsiObjects");
  if (objects < 0 || upper(d.element(objects).name) != "RSIOBJECTS") return fail("RSI context: no <RSIObjects>");
  bool has_ethernet = false;
  for (int o = d.element(objects).first_child; o >= 0; o = d.element(o).next_sibling) {
    auto type = attr_ci(d, o, "ObjType");
    if (!type) continue;
    const std::string t = upper(*type);
    const int params = child_ci(d, o, "Parameters");
    auto param = [&](std::string_view name) -> std::optional<std::string_view> {
      if (params < 0) return std::nullopt;
      for (int p = d.element(params).first_child; p >= 0; p = d.element(p).next_sibling) {
        auto n = attr_ci(d, p, "Name");
        if (n && upper(*n) == upper(name)) return attr_ci(d, p, "ParamValue");
      }
      return std::nullopt;
    };
    auto number = [&](std::string_view name, double& v) -> RsiConfigResult {
      auto s = param(name);
      if (!s) return fail("RSI context: " + t + " lacks parameter " + std::string(name));
      if (!detail::parse_finite_double(*s, v)) return fail("RSI context: " + t + " parameter " + std::string(name) + " is not a number");
      return {};
    };
    if (t == "ETHERNET") {
      has_ethernet = true;
      if (auto cf = param("ConfigFile")) out.ethernet_config_file = std::string(*cf);
      double v = 0;
      RsiConfigResult r = number("Timeout", v);
      if (!r.ok) return r;
      if (v < 0 || v != std::floor(v)) return fail("RSI context: ETHERNET Timeout must be a non-negative integer");
      out.timeout_packets = static_cast<int>(v);
      if (param("Precision")) {
        r = number("Precision", v);
        if (!r.ok) return r;
        out.precision = static_cast<int>(v);
      }
    } else if (t == "AXISCORR") {
      out.has_axiscorr = true;
      for (int i = 0; i < 6; ++i) {
        RsiConfigResult r = number("LowerLimA" + std::to_string(i + 1), out.axiscorr_lower_deg[static_cast<std::size_t>(i)]);
        if (!r.ok) return r;
        r = number("UpperLimA" + std::to_string(i + 1), out.axiscorr_upper_deg[static_cast<std::size_t>(i)]);
        if (!r.ok) return r;
      }
    } else if (t == "AXISCORRMON") {
      out.has_axiscorrmon = true;
      for (int i = 0; i < 6; ++i) {
        RsiConfigResult r = number("MaxA" + std::to_string(i + 1), out.axiscorrmon_max_deg[static_cast<std::size_t>(i)]);
        if (!r.ok) return r;
      }
    }
  }
  if (!has_ethernet) return fail("RSI context: no ETHERNET object");
  return {};
}

std::optional<CorrectionMode> parse_rsi_on_mode(std::string_view krl) {
  // KRL is case-insensitive; comments start with ';'.
  std::istringstream in{std::string(krl)};
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t semi = line.find(';');
    if (semi != std::string::npos) line.resize(semi);
    const std::string u = upper(line);
    const std::size_t on = u.find("RSI_ON");
    if (on == std::string::npos) continue;
    const std::size_t open = u.find('(', on);
    const std::size_t close = u.find(')', on);
    if (open == std::string::npos || close == std::string::npos || close < open) continue;
    std::string arg = u.substr(open + 1, close - open - 1);
    arg.erase(std::remove_if(arg.begin(), arg.end(), [](char c) { return std::isspace(static_cast<unsigned char>(c)); }), arg.end());
    if (arg == "#ABSOLUTE") return CorrectionMode::kAbsolute;
    return CorrectionMode::kRelative;  // "#RELATIVE" or no argument (KUKA's default)
  }
  return std::nullopt;
}

RsiConfigResult protocol_options_from(const RsiEthernetConfig& c, CorrectionMode mode, RsiProtocolOptions& out) {
  out.sen_type = c.sen_type;
  out.correction_mode = mode;
  // The correction element: six RECEIVE tags "<name>.A1".."<name>.A6" or "<name>.X".."<name>.C".
  static const char* kAxis[6] = {"A1", "A2", "A3", "A4", "A5", "A6"};
  static const char* kCart[6] = {"X", "Y", "Z", "A", "B", "C"};
  bool found = false;
  for (const RsiReceiveElement& e : c.receive) {
    const std::size_t dot = e.tag.find('.');
    if (dot == std::string::npos) continue;
    const std::string name = e.tag.substr(0, dot);
    for (int space = 0; space < 2 && !found; ++space) {
      const char* const* names = space == 0 ? kAxis : kCart;
      int present = 0;
      for (int i = 0; i < 6; ++i) {
        const std::string want = name + "." + names[i];
        for (const RsiReceiveElement& f : c.receive) present += f.tag == want && f.type == "DOUBLE";
      }
      if (present == 6) {
        if (!xml::is_valid_name(name)) return fail("RSI Ethernet config: correction tag '" + name + "' is not an XML name");
        out.correction_tag = name;
        out.correction_space = space == 0 ? CorrectionSpace::kAxis : CorrectionSpace::kCartesian;
        found = true;
      }
    }
    if (found) break;
  }
  if (!found) return fail("RSI Ethernet config: RECEIVE has no correction element with six DOUBLE values (<tag>.A1..A6 or <tag>.X..C)");
  unsigned required = kRobIpoc;
  for (const std::string& t : c.send_tags) {
    const std::string u = upper(t);
    if (u == "DEF_RIST") required |= kRobRIst;
    else if (u == "DEF_RSOL") required |= kRobRSol;
    else if (u == "DEF_AIPOS") required |= kRobAIPos;
    else if (u == "DEF_ASPOS") required |= kRobASPos;
    else if (u == "DEF_DELAY") required |= kRobDelay;
  }
  // The start pose comes from ASPos, or from AIPos when the config sends no ASPos (rsi_client.h).
  if (!(required & (kRobASPos | kRobAIPos)))
    return fail("RSI Ethernet config: SEND must contain DEF_ASPos or DEF_AIPos (the client needs the start pose)");
  out.required_rob_elements = required;
  // What the config sets must also be usable by the codec (a SENTYPE too long or with control
  // characters): refuse the file here, naming it, rather than fail later at the session's start.
  try {
    out.validate();
  } catch (const std::invalid_argument& e) {
    return fail(std::string("RSI Ethernet config: ") + e.what());
  }
  return {};
}

std::string read_text_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot open '" + path + "'");
  std::string s;
  char buf[4096];
  while (f.read(buf, sizeof buf) || f.gcount() > 0) {
    s.append(buf, static_cast<std::size_t>(f.gcount()));
    if (s.size() > (1u << 20)) throw std::runtime_error("'" + path + "' is larger than 1 MiB");
  }
  return s;
}

}  // namespace topspin::kuka
