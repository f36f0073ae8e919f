#include "clients/oldexctl/tree_output.h"

#include <cstdio>
#include <memory>

#include "clients/oldexctl/command_error.h"
#include "clients/oldexctl/output_file.h"
#include "common/iti/render.h"

namespace oldex::oldexctl {

std::string FormatFromPath(const std::string& path) {
  for (const char* ext : {"json", "dot", "svg", "png"}) {
    if (path.size() > 4 && path.ends_with(std::string(".") + ext)) return ext;
  }
  return "text";
}

void WriteTree(const iti::Tree& tree, const TreeOutput& out) {
  std::string body;
  if (out.format == "text") {
    if (out.legend) body = iti::TextLegend(tree);
    body += iti::ToText(tree);
  } else if (out.format == "json") {
    body = iti::ToJson(tree);
  } else {  // dot, svg, png
    body = iti::ToDot(tree, {.title = out.title, .highlight = {}});
  }
  if (out.format == "svg" || out.format == "png") {
    if (out.path == "-" || out.path.empty()) {
      throw UsageError("--format " + out.format + " writes a picture: give a file to write it to");
    }
    OutputFile(out.path).Finish();  // a path that cannot be written is the user's, not Graphviz's
    // Graphviz lays the picture out; we only write the DOT it reads.  The path goes to the
    // shell single-quoted, its own quotes escaped.
    std::string quoted = "'";
    for (char ch : out.path) quoted += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
    quoted += "'";
    const std::string cmd = "dot -T" + out.format + " -o " + quoted;
    std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "w"), pclose);
    if (!pipe) throw CommandError{"cannot run Graphviz 'dot'"};
    std::fwrite(body.data(), 1, body.size(), pipe.get());
    if (pclose(pipe.release()) != 0) {
      throw CommandError{"Graphviz 'dot' failed (is graphviz installed?) writing " + out.path};
    }
    return;
  }
  OutputFile file(out.path);
  file.stream() << body;
  file.Finish();
}

}  // namespace oldex::oldexctl
