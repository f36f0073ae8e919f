// assets.h — the page's files, embedded in oldex-web at build time (clients/web/assets/), so
// the gateway serves everything itself: no CDN, no files to install beside it.
#pragma once

#include <optional>
#include <string_view>

namespace oldex::web {

struct Asset {
  std::string_view body;
  std::string_view content_type;
};

// FindAsset: the file `name` ("index.html", "app.js", …), if the page has it.
std::optional<Asset> FindAsset(std::string_view name);

}  // namespace oldex::web
