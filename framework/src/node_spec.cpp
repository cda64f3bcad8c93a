#include <algorithm>
#include <stdexcept>

#include "topspin/node.h"

namespace topspin {

Json PortSpec::to_json() const {
  return {{"name", name}, {"type", type}, {"doc", doc}, {"optional", optional}, {"fan_in", fan_in}};
}

NodeSpec::NodeSpec(std::string type, std::string summary) : type_(std::move(type)), summary_(std::move(summary)) {}

NodeSpec& NodeSpec::add_input(PortSpec port) {
  if (find_input(port.name) || find_output(port.name))
    throw std::logic_error("node type '" + type_ + "' declares port '" + port.name + "' twice");
  inputs_.push_back(std::move(port));
  return *this;
}
NodeSpec& NodeSpec::add_output(PortSpec port) {
  if (find_input(port.name) || find_output(port.name))
    throw std::logic_error("node type '" + type_ + "' declares port '" + port.name + "' twice");
  outputs_.push_back(std::move(port));
  return *this;
}
NodeSpec& NodeSpec::param(ParamSpec p) {
  if (find_param(p.name())) throw std::logic_error("node type '" + type_ + "' declares parameter '" + p.name() + "' twice");
  params_.push_back(std::move(p));
  return *this;
}
NodeSpec& NodeSpec::shared_params(const std::string& group, const std::vector<ParamSpec>& params) {
  if (group.empty() || group.find('.') != std::string::npos)
    throw std::logic_error("node type '" + type_ + "': a shared parameter group is one name without dots");
  for (const auto& g : shared_groups_)
    if (g == group) throw std::logic_error("node type '" + type_ + "' declares shared group '" + group + "' twice");
  shared_groups_.push_back(group);
  for (ParamSpec p : params) {
    p.rename(group + "." + p.name());
    param(std::move(p));
  }
  return *this;
}
std::string NodeSpec::shared_group_of(std::string_view param) const {
  for (const auto& g : shared_groups_)
    if (param.size() > g.size() + 1 && param.substr(0, g.size()) == g && param[g.size()] == '.') return g;
  return {};
}
NodeSpec& NodeSpec::doc(std::string text) {
  doc_ = std::move(text);
  return *this;
}
NodeSpec& NodeSpec::rule(NodeRule fn) {
  if (!fn) throw std::logic_error("node type '" + type_ + "': empty rule");
  rules_.push_back(std::move(fn));
  return *this;
}
NodeSpec& NodeSpec::rule(ParamRule fn) {
  if (!fn) throw std::logic_error("node type '" + type_ + "': empty rule");
  rules_.push_back([fn = std::move(fn)](const RuleContext& c) { fn(c.params()); });
  return *this;
}
void NodeSpec::check_rules(const RuleContext& context) const {
  for (const auto& r : rules_) r(context);
}

RuleContext::RuleContext(const NodeSpec& spec, const Params& params, const std::vector<std::string>* connected)
    : spec_(spec), params_(params), connected_(connected) {}

bool RuleContext::connected(std::string_view port) const {
  if (!spec_.find_input(port) && !spec_.find_output(port))
    throw std::logic_error("a rule of node type '" + spec_.type() + "' asks whether port '" + std::string(port) +
                           "' is connected, but the type declares no such port");
  if (!connected_) throw Undetermined{};
  return std::find(connected_->begin(), connected_->end(), port) != connected_->end();
}
NodeSpec& NodeSpec::dynamic_ports(DynamicPorts fn) {
  dynamic_ports_ = std::move(fn);
  return *this;
}

const ParamSpec* NodeSpec::find_param(std::string_view name) const {
  for (const auto& p : params_)
    if (p.name() == name) return &p;
  return nullptr;
}
const PortSpec* NodeSpec::find_input(std::string_view name) const {
  for (const auto& p : inputs_)
    if (p.name == name) return &p;
  return nullptr;
}
const PortSpec* NodeSpec::find_output(std::string_view name) const {
  for (const auto& p : outputs_)
    if (p.name == name) return &p;
  return nullptr;
}

NodeSpec NodeSpec::resolved(const Params& params) const {
  NodeSpec copy = *this;
  copy.dynamic_ports_ = nullptr;
  if (dynamic_ports_) dynamic_ports_(params, copy);
  return copy;
}

Json NodeSpec::to_json() const {
  Json j = {{"type", type_}, {"summary", summary_}, {"doc", doc_}, {"dynamic_ports", has_dynamic_ports()}};
  j["inputs"] = Json::array();
  for (const auto& p : inputs_) j["inputs"].push_back(p.to_json());
  j["outputs"] = Json::array();
  for (const auto& p : outputs_) j["outputs"].push_back(p.to_json());
  j["params"] = Json::array();
  for (const auto& p : params_) j["params"].push_back(p.to_json());
  j["shared_groups"] = shared_groups_;
  return j;
}

}  // namespace topspin
