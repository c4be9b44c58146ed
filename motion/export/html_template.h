// The self-contained HTML viewer page the HTML export fills in: inline CSS
// and JavaScript (canvas 2D, no network), with two placeholders,
// kHtmlTitlePlaceholder (HTML-escaped text) and kHtmlDataPlaceholder (the
// motion's JSON document, y-up, with every '<' written as \u003c).
//
// The page draws both people as coloured skeleton lines (person 1
// kHtmlPersonColors[0], person 2 [1]) over a ground grid at the lowest joint
// height, and has play/pause, a frame slider, a frame counter, orbit by mouse
// drag, zoom by wheel, and a caption with class, seed and index. A URL
// fragment or query "frame=N" opens it paused at frame N (0-based); "yaw=D"
// and "pitch=D" (degrees) set the view.
//
// Used by html_writer.cc only. Immutable data; thread-safe.
#ifndef MUGL_MOTION_EXPORT_HTML_TEMPLATE_H_
#define MUGL_MOTION_EXPORT_HTML_TEMPLATE_H_

#include "absl/strings/string_view.h"

namespace mugl {

inline constexpr char kHtmlTitlePlaceholder[] = "@@MUGL_TITLE@@";
inline constexpr char kHtmlDataPlaceholder[] = "@@MUGL_DATA@@";

// The skeleton colours, as "#rrggbb", and as RGB for tests that look for them
// in screenshots.
inline constexpr const char* kHtmlPersonColors[2] = {"#e4572e", "#2e86de"};
inline constexpr unsigned char kHtmlPersonRgb[2][3] = {{0xe4, 0x57, 0x2e},
                                                       {0x2e, 0x86, 0xde}};

// The page, with each placeholder appearing exactly once.
absl::string_view HtmlViewerTemplate();

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_HTML_TEMPLATE_H_
