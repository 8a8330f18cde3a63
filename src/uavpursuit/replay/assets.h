// The viewer's own files (web/viewer/), embedded at build time by cmake/embed_text.cmake into a generated
// source (build/generated/uavpursuit/replay_assets.cc), so a replay always matches the binary that wrote it.
#pragma once

namespace uavpursuit::replay {

extern const char* const kViewerHtml;  ///< web/viewer/replay.html: the page, with {{NAME}} placeholders
extern const char* const kViewerCss;   ///< web/viewer/replay.css
extern const char* const kViewerJs;    ///< web/viewer/replay.js: the viewer (an ES module)

}  // namespace uavpursuit::replay
