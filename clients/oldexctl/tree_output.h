// tree_output.h — how oldexctl writes a tree (`iti --tree-out`, `replay --trees-out`, `tree`).
//
//   text  the ITI text format (docs/tree_text_format.md); with `legend` (oldexctl's trees), a
//         first line "classes: A B …" names the order of every node's counts
//   json  nested JSON with class names (iti::ToJson; `oldexctl tree` prints the API's
//         oldex.v1.Tree instead, as every -o json does)
//   dot   Graphviz DOT
//   svg, png  the DOT laid out by Graphviz's `dot` (needs graphviz installed, and a file)
#pragma once

#include <string>
#include <vector>

#include "common/iti/tree.h"

namespace oldex::oldexctl {

struct TreeOutput {
  std::string format = "text";  // one of kTreeFormats
  std::string path = "-";       // a file, or "-" for stdout (not for svg/png)
  std::string title;            // dot, svg, png: the picture's title
  bool legend = false;          // text: the "classes:" line first
};

// The formats WriteTree accepts, for --format checks.
inline const std::vector<std::string> kTreeFormats = {"text", "json", "dot", "svg", "png"};

// FormatFromPath: the format a file's extension names (.json .dot .svg .png), else "text".
std::string FormatFromPath(const std::string& path);

// WriteTree writes `tree` as `out` says; throws a CommandError (usage: svg/png to stdout, a file
// that cannot be written; refused: Graphviz missing or failing on a file it could write).
void WriteTree(const iti::Tree& tree, const TreeOutput& out);

}  // namespace oldex::oldexctl
