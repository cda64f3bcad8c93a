// libtorch's process-wide settings as a shared parameter group: a graph sets them once as
// settings.torch.{threads}, and every node that runs a network through libtorch reads the same
// value. The thread count is a property of the process, not of one node, so it is a graph
// setting; a node's own params.torch.threads would still change it for the whole process.
//   settings: {torch: {threads: 2}}
#pragma once

#include <topspin/node.h>

namespace topspin::domain_params {

inline void add_torch_params(NodeSpec& spec) {
  spec.shared_params("torch", {ParamSpec::integer("threads", 1).min(1).max(64).doc(
                                  "libtorch intra-op threads of the process (one value for every node of the graph).")});
}

inline int torch_threads_from_params(const Params& p) { return static_cast<int>(p.integer("torch.threads")); }

}  // namespace topspin::domain_params
