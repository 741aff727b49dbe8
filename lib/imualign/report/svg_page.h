#pragma once
// One PLplot svg-device session writing one figure, shared by the study and sweep reports, with the reports'
// colour-blind-safe palette. PLplot keeps global state: one SvgPage at a time (the reports are single-threaded).
#include <array>
#include <cstddef>
#include <filesystem>
#include <string>

namespace imualign::report::plot {

// Colour-blind-safe palette (Okabe & Ito 2008), indices into PLplot's cmap0.
struct Rgb {
  int r, g, b;
};
inline constexpr std::array<Rgb, 9> kPalette{{{255, 255, 255},    // 0 background
                                              {0, 0, 0},          // 1 black: frame, text, truth axis
                                              {0, 114, 178},      // 2 blue
                                              {213, 94, 0},       // 3 vermillion
                                              {0, 158, 115},      // 4 bluish green
                                              {204, 121, 167},    // 5 reddish purple
                                              {230, 159, 0},      // 6 orange
                                              {110, 110, 110},    // 7 grey: all windows, reference rays
                                              {200, 200, 200}}};  // 8 light grey: grid
inline constexpr int kBlack = 1, kGrey = 7, kLightGrey = 8, kFirstSeries = 2, kSeriesColours = 5;
inline constexpr int kTranslucentBase = 10;  // kTranslucentBase + series colour: the same colour at kBandAlpha
inline constexpr double kBandAlpha = 0.22;   // light enough that overlapping ±SD bands stay distinguishable

inline int series_colour(std::size_t i) {
  return kFirstSeries + static_cast<int>(i % kSeriesColours);
}

/// One PLplot session writing one SVG page (width x height user units) to a temporary file.
class SvgPage {
 public:
  SvgPage(int width, int height);
  SvgPage(const SvgPage&) = delete;
  SvgPage& operator=(const SvgPage&) = delete;
  ~SvgPage();
  /// Ends the session and returns the SVG with every id prefixed, so several figures can share one HTML page.
  std::string finish(const std::string& id_prefix);

 private:
  std::filesystem::path path_;
  bool open_ = true;
};

/// The title of a page of panels, centred in the band of `title_band` (a fraction of the page height) at its top,
/// in page coordinates (the viewport and window are reset to the whole page).
void page_title(const std::string& title, double title_band);

/// A straight line segment in world coordinates.
void line(double x0, double y0, double x1, double y1);

}  // namespace imualign::report::plot
