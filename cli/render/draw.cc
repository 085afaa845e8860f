#include "cli/render/draw.h"

#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

namespace cimarl::render {
namespace {

constexpr double kTitleHeight = 52.0;  // pixels above the world
constexpr double kMargin = 0.06;       // of the view's side, on each side of the region
constexpr double kGrid = 0.5;          // metres between grid lines
constexpr double kTwoPi = 6.283185307179586;

struct Rgb {
  double r, g, b;
};

// One colour per agent (Tableau 10), repeated past ten.
Rgb agent_colour(size_t agent) {
  static const Rgb kPalette[] = {{0.12, 0.47, 0.71}, {1.00, 0.50, 0.05}, {0.17, 0.63, 0.17},
                                 {0.84, 0.15, 0.16}, {0.58, 0.40, 0.74}, {0.55, 0.34, 0.29},
                                 {0.89, 0.47, 0.76}, {0.50, 0.50, 0.50}, {0.74, 0.74, 0.13},
                                 {0.09, 0.75, 0.81}};
  return kPalette[agent % (sizeof(kPalette) / sizeof(kPalette[0]))];
}

// A square region of the world (metres, y up) on the device (pixels, y down).
struct View {
  double x_min = 0, y_min = 0, side = 1;  // the region
  double scale = 1, left = 0, top = 0;    // pixels per metre, the region's top-left pixel
  double px(double x) const { return left + (x - x_min) * scale; }
  double py(double y) const { return top + (y_min + side - y) * scale; }
};

// The frame's region, grown (without walls) to every path point, agent body and target.
View fit_view(const EpisodeTrace& t, double width, double height) {
  const sim::SceneFrame& f = t.first;
  double x0 = f.x_min, x1 = f.x_max, y0 = f.y_min, y1 = f.y_max;
  auto grow = [&](sim::ScenePoint p, double r) {
    x0 = std::min(x0, p.x - r), x1 = std::max(x1, p.x + r);
    y0 = std::min(y0, p.y - r), y1 = std::max(y1, p.y + r);
  };
  if (!f.walls) {
    for (size_t a = 0; a < t.paths.size(); ++a) {
      const double r = a < f.agents.size() ? f.agents[a].radius : 0.0;
      for (const sim::ScenePoint& p : t.paths[a]) grow(p, r);
    }
    for (const sim::SceneTarget& g : f.targets) {
      grow(g.position, std::max(g.radius, g.reach_radius));
    }
  }
  const double region = std::max(x1 - x0, y1 - y0);
  View v;
  v.side = region * (1 + 2 * kMargin);
  v.x_min = 0.5 * (x0 + x1) - 0.5 * v.side;
  v.y_min = 0.5 * (y0 + y1) - 0.5 * v.side;
  v.scale = std::min(width, height - kTitleHeight) / v.side;
  v.left = 0.5 * (width - v.side * v.scale);
  v.top = kTitleHeight;
  return v;
}

void set_colour(cairo_t* cr, Rgb c, double alpha = 1.0) {
  cairo_set_source_rgba(cr, c.r, c.g, c.b, alpha);
}

void circle(cairo_t* cr, const View& v, sim::ScenePoint p, double radius_m) {
  cairo_new_sub_path(cr);
  cairo_arc(cr, v.px(p.x), v.py(p.y), radius_m * v.scale, 0, kTwoPi);
}

void line(cairo_t* cr, const View& v, sim::ScenePoint a, sim::ScenePoint b) {
  cairo_move_to(cr, v.px(a.x), v.py(a.y));
  cairo_line_to(cr, v.px(b.x), v.py(b.y));
}

sim::ScenePoint ahead(const sim::SceneAgent& a, double distance) {
  return {a.position.x + distance * std::cos(a.yaw), a.position.y + distance * std::sin(a.yaw)};
}

void draw_arena(cairo_t* cr, const View& v, const sim::SceneFrame& f) {
  cairo_set_source_rgb(cr, 0.92, 0.92, 0.92);
  cairo_set_line_width(cr, 1.0);
  for (double g = std::ceil(v.x_min / kGrid) * kGrid; g <= v.x_min + v.side; g += kGrid) {
    line(cr, v, {g, v.y_min}, {g, v.y_min + v.side});
  }
  for (double g = std::ceil(v.y_min / kGrid) * kGrid; g <= v.y_min + v.side; g += kGrid) {
    line(cr, v, {v.x_min, g}, {v.x_min + v.side, g});
  }
  cairo_stroke(cr);
  if (f.walls) {  // the arena's walls
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    cairo_set_line_width(cr, 5.0);
  } else {  // the region episodes start in
    const double dash[] = {6.0, 4.0};
    cairo_set_dash(cr, dash, 2, 0);
    cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
    cairo_set_line_width(cr, 1.0);
  }
  cairo_rectangle(cr, v.px(f.x_min), v.py(f.y_max), (f.x_max - f.x_min) * v.scale,
                  (f.y_max - f.y_min) * v.scale);
  cairo_stroke(cr);
  cairo_set_dash(cr, nullptr, 0, 0);
}

void draw_targets(cairo_t* cr, const View& v, const sim::SceneFrame& f) {
  const Rgb grey{0.3, 0.3, 0.3};
  for (const sim::SceneTarget& g : f.targets) {
    const Rgb c = g.agent >= 0 ? agent_colour(static_cast<size_t>(g.agent)) : grey;
    switch (g.kind) {
      case sim::SceneTarget::Kind::kLandmark:
        if (g.reach_radius > 0) {  // the coverage radius, faint
          circle(cr, v, g.position, g.reach_radius);
          set_colour(cr, grey, 0.12);
          cairo_fill(cr);
        }
        circle(cr, v, g.position, g.radius);
        set_colour(cr, grey, 0.9);
        cairo_fill(cr);
        break;
      case sim::SceneTarget::Kind::kArea:
        circle(cr, v, g.position, g.radius);
        set_colour(cr, grey, 0.10);
        cairo_fill_preserve(cr);
        set_colour(cr, grey, 0.8);
        cairo_set_line_width(cr, 2.0);
        cairo_stroke(cr);
        break;
      case sim::SceneTarget::Kind::kGoal: {
        const double reach = g.reach_radius > 0 ? g.reach_radius : g.radius;
        circle(cr, v, g.position, reach);
        set_colour(cr, c, 0.12);
        cairo_fill_preserve(cr);
        const double dash[] = {5.0, 3.0};
        cairo_set_dash(cr, dash, 2, 0);
        set_colour(cr, c, 0.9);
        cairo_set_line_width(cr, 1.5);
        cairo_stroke(cr);
        cairo_set_dash(cr, nullptr, 0, 0);
        const double s = 5.0;  // a plus at the centre, pixels
        const double x = v.px(g.position.x), y = v.py(g.position.y);
        cairo_move_to(cr, x - s, y), cairo_line_to(cr, x + s, y);
        cairo_move_to(cr, x, y - s), cairo_line_to(cr, x, y + s);
        cairo_stroke(cr);
        break;
      }
    }
  }
}

// A body outline (robots: with a heading tick), filled with `fill_alpha`.
void draw_body(cairo_t* cr, const View& v, const sim::SceneAgent& a, Rgb c, double fill_alpha,
               double line_alpha) {
  circle(cr, v, a.position, a.radius);
  set_colour(cr, c, fill_alpha);
  cairo_fill_preserve(cr);
  set_colour(cr, c, line_alpha);
  cairo_set_line_width(cr, 1.5);
  cairo_stroke(cr);
  if (a.has_heading) {
    line(cr, v, a.position, ahead(a, a.radius * 1.6));
    cairo_set_line_width(cr, 2.0);
    cairo_stroke(cr);
  }
}

void draw_starts(cairo_t* cr, const View& v, const sim::SceneFrame& f) {
  for (size_t k = 0; k < f.agents.size(); ++k) {
    const Rgb c = agent_colour(k);
    draw_body(cr, v, f.agents[k], c, 0.0, 0.45);
  }
}

void draw_paths(cairo_t* cr, const View& v, const EpisodeTrace& t) {
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  for (size_t k = 0; k < t.paths.size(); ++k) {
    const auto& path = t.paths[k];
    if (path.empty()) continue;
    cairo_move_to(cr, v.px(path[0].x), v.py(path[0].y));
    for (const sim::ScenePoint& p : path) cairo_line_to(cr, v.px(p.x), v.py(p.y));
    set_colour(cr, agent_colour(k), 0.9);
    cairo_set_line_width(cr, 2.0);
    cairo_stroke(cr);
  }
}

void draw_rays(cairo_t* cr, const View& v, const sim::SceneFrame& f) {
  for (size_t k = 0; k < f.agents.size(); ++k) {
    const sim::SceneAgent& a = f.agents[k];
    if (a.ray_ends.empty()) continue;
    for (const sim::ScenePoint& end : a.ray_ends) line(cr, v, a.position, end);
    set_colour(cr, agent_colour(k), 0.2);
    cairo_set_line_width(cr, 1.0);
    cairo_stroke(cr);
    for (const sim::ScenePoint& end : a.ray_ends) {
      cairo_new_sub_path(cr);
      cairo_arc(cr, v.px(end.x), v.py(end.y), 1.6, 0, kTwoPi);
    }
    set_colour(cr, agent_colour(k), 0.7);
    cairo_fill(cr);
  }
}

void draw_ends(cairo_t* cr, const View& v, const sim::SceneFrame& f) {
  for (size_t k = 0; k < f.agents.size(); ++k) {
    const sim::SceneAgent& a = f.agents[k];
    const Rgb c = agent_colour(k);
    draw_body(cr, v, a, c, 0.45, 1.0);
    const double x = v.px(a.position.x), y = v.py(a.position.y);
    const double s = std::max(6.0, a.radius * v.scale);  // marker half-size, pixels
    if (a.event == sim::SceneEvent::kCollided) {         // a cross where it collided
      cairo_move_to(cr, x - s, y - s), cairo_line_to(cr, x + s, y + s);
      cairo_move_to(cr, x - s, y + s), cairo_line_to(cr, x + s, y - s);
      cairo_set_source_rgb(cr, 0.8, 0.0, 0.0);
      cairo_set_line_width(cr, 3.0);
      cairo_stroke(cr);
    } else if (a.event == sim::SceneEvent::kReached) {  // a filled diamond where it arrived
      const double d = 0.6 * s;
      cairo_move_to(cr, x, y - d), cairo_line_to(cr, x + d, y);
      cairo_line_to(cr, x, y + d), cairo_line_to(cr, x - d, y);
      cairo_close_path(cr);
      set_colour(cr, c);
      cairo_fill_preserve(cr);
      cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
      cairo_set_line_width(cr, 1.5);
      cairo_stroke(cr);
    }
  }
}

const char* event_name(sim::SceneEvent e) {
  switch (e) {
    case sim::SceneEvent::kReached:
      return "reached";
    case sim::SceneEvent::kCollided:
      return "collided";
    case sim::SceneEvent::kNone:
      break;
  }
  return "";
}

void draw_title(cairo_t* cr, const EpisodeTrace& t, double width) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
  cairo_set_font_size(cr, 15.0);
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%s  %s  episode %d  (%d steps)", t.scenario.c_str(),
                t.algorithm.c_str(), t.episode, t.steps);
  cairo_move_to(cr, 10, 20);
  cairo_show_text(cr, buf);
  std::string metrics;
  for (size_t k = 0; k < t.metric_names.size() && k < t.metrics.size(); ++k) {
    std::snprintf(buf, sizeof(buf), "%s %.3f   ", t.metric_names[k].c_str(), t.metrics[k]);
    metrics += buf;
  }
  std::snprintf(buf, sizeof(buf), "return %.3f", t.episode_return);
  metrics += buf;
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 13.0);
  cairo_move_to(cr, 10, 40);
  cairo_show_text(cr, metrics.c_str());
  // Agent colours, right-aligned on the first line, with each one's outcome.
  double x = width - 10;
  for (size_t k = t.last.agents.size(); k-- > 0;) {
    const sim::SceneAgent& a = t.last.agents[k];
    std::snprintf(buf, sizeof(buf), "%s %zu%s%s", a.has_heading ? "robot" : "agent", k,
                  a.event == sim::SceneEvent::kNone ? "" : " ", event_name(a.event));
    cairo_text_extents_t ext;
    cairo_text_extents(cr, buf, &ext);
    x -= ext.x_advance;
    set_colour(cr, agent_colour(k));
    cairo_move_to(cr, x, 20);
    cairo_show_text(cr, buf);
    x -= 14;
  }
}

void draw(cairo_t* cr, const EpisodeTrace& t, double width, double height) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  const View v = fit_view(t, width, height);
  draw_arena(cr, v, t.first);
  draw_targets(cr, v, t.first);
  draw_starts(cr, v, t.first);
  draw_paths(cr, v, t);
  draw_rays(cr, v, t.last);
  draw_ends(cr, v, t.last);
  draw_title(cr, t, width);
}

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* c) const { cairo_destroy(c); }
};
using Surface = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using Context = std::unique_ptr<cairo_t, ContextDeleter>;

void check(cairo_status_t status, const std::string& path) {
  if (status != CAIRO_STATUS_SUCCESS) {
    throw std::runtime_error(path + ": cannot write (cairo: " + cairo_status_to_string(status) +
                             ")");
  }
}

void check_width(const DrawOptions& options) {
  if (options.width < 100) {
    throw std::invalid_argument("DrawOptions.width must be >= 100, got " +
                                std::to_string(options.width));
  }
}

}  // namespace

void write_svg(const EpisodeTrace& trace, const std::string& path, const DrawOptions& options) {
  check_width(options);
  const double w = options.width, h = options.width + kTitleHeight;
  Surface surface(cairo_svg_surface_create(path.c_str(), w, h));
  check(cairo_surface_status(surface.get()), path);
  {
    Context cr(cairo_create(surface.get()));
    draw(cr.get(), trace, w, h);
    check(cairo_status(cr.get()), path);
  }
  cairo_surface_finish(surface.get());  // writes the file
  check(cairo_surface_status(surface.get()), path);
}

static cairo_status_t append_to_string(void* closure, const unsigned char* data,
                                       unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

std::string svg_text(const EpisodeTrace& trace, const DrawOptions& options) {
  check_width(options);
  const double w = options.width, h = options.width + kTitleHeight;
  std::string text;
  Surface surface(cairo_svg_surface_create_for_stream(append_to_string, &text, w, h));
  check(cairo_surface_status(surface.get()), "SVG text");
  {
    Context cr(cairo_create(surface.get()));
    draw(cr.get(), trace, w, h);
    check(cairo_status(cr.get()), "SVG text");
  }
  cairo_surface_finish(surface.get());
  check(cairo_surface_status(surface.get()), "SVG text");
  return text;
}

void write_png(const EpisodeTrace& trace, const std::string& path, const DrawOptions& options) {
  check_width(options);
  const int w = options.width, h = options.width + static_cast<int>(kTitleHeight);
  Surface surface(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, w, h));
  check(cairo_surface_status(surface.get()), path);
  {
    Context cr(cairo_create(surface.get()));
    draw(cr.get(), trace, w, h);
    check(cairo_status(cr.get()), path);
  }
  check(cairo_surface_write_to_png(surface.get(), path.c_str()), path);
}

}  // namespace cimarl::render
