# common/iti — the ITI inducer.  Public headers: schema.h, tree.h, inducer.h, render.h,
# prune.h, tree_proto.h.  value_counts, split, sort_keys and incremental_tree are internal.
oldex_library(oldex_iti
  SOURCES schema.cc tree.cc value_counts.cc split.cc sort_keys.cc incremental_tree.cc inducer.cc
    render.cc prune.cc
  DEPS oldex_util nlohmann_json::nlohmann_json)

oldex_library(oldex_iti_proto SOURCES tree_proto.cc DEPS oldex_iti oldex_proto)
