// render.h — people-readable renderings of a Tree.  Each is a pure function of the tree
// (fixed number formatting, no timings, no instance order), so equal trees give identical text.
//
//   ToText(tree)  the ITI preorder text format (docs/tree_text_format.md):
//                   glucose < 127.5  [500 268 ]
//                   | age < 28.5  [391 94 ]
//                   | | -> no  [104 0 ]
//   ToJson(tree)  nested JSON with class names, tests and counts
//   ToDot(tree)   Graphviz DOT; `highlight` marks nodes (e.g. tests that changed) in red
#pragma once

#include <set>
#include <string>

#include "common/iti/tree.h"

namespace oldex::iti {

std::string ToText(const Tree& tree);
// TextLegend: "classes: A B …\n", the classes in the order ToText lists every node's counts.
std::string TextLegend(const Tree& tree);
std::string ToJson(const Tree& tree, int indent = 2);

struct DotOptions {
  std::string title;
  std::set<std::uint32_t> highlight;  // node indices to draw in red
};
std::string ToDot(const Tree& tree, const DotOptions& options = {});

}  // namespace oldex::iti
