// An episode drawn with cairo: the arena (walls or the nominal view), targets (landmarks
// with their coverage radius, target areas, goals with their reach circle), start poses,
// each agent's path in its colour, its lidar rays and body at the end, where it collided
// (a cross) or arrived (a filled diamond), and a title with the episode's metrics.
#pragma once

#include <string>

#include "cli/render/episode_trace.h"

namespace cimarl::render {

struct DrawOptions {
  int width = 800;  // pixels (PNG) or points (SVG); the height adds the title band
};

// Write `trace` to `path`; throw std::runtime_error "<path>: <cairo's status>" on failure.
void write_svg(const EpisodeTrace& trace, const std::string& path, const DrawOptions& options = {});
void write_png(const EpisodeTrace& trace, const std::string& path, const DrawOptions& options = {});
// The SVG document write_svg writes, as text (for pages that inline it).
std::string svg_text(const EpisodeTrace& trace, const DrawOptions& options = {});

}  // namespace cimarl::render
