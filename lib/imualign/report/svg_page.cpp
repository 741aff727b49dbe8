#include "imualign/report/svg_page.h"

#include <fmt/format.h>
#include <plplot/plplot.h>
#include <unistd.h>

#include <atomic>

#include "imualign/core/file_read.h"

namespace imualign::report::plot {
namespace {

void replace_all(std::string& s, const std::string& from, const std::string& to) {
  for (std::size_t pos = s.find(from); pos != std::string::npos; pos = s.find(from, pos + to.size()))
    s.replace(pos, from.size(), to);
}

}  // namespace

SvgPage::SvgPage(int width, int height) {
  static std::atomic<int> counter{0};
  path_ = std::filesystem::temp_directory_path() /
          fmt::format("imualign-figure-{}-{}.svg", static_cast<long>(::getpid()), counter++);
  plsdev("svg");
  plsfnam(path_.string().c_str());
  plsetopt("geometry", fmt::format("{}x{}", width, height).c_str());
  plscmap0n(kTranslucentBase + static_cast<int>(kPalette.size()));
  for (std::size_t i = 0; i < kPalette.size(); ++i) {
    plscol0(static_cast<PLINT>(i), kPalette[i].r, kPalette[i].g, kPalette[i].b);
    plscol0a(kTranslucentBase + static_cast<PLINT>(i), kPalette[i].r, kPalette[i].g, kPalette[i].b, kBandAlpha);
  }
  plinit();
  pladv(0);
  plcol0(kBlack);
}

// plend1(), not plend(): plend() also unloads the device drivers and fonts, and the next figure's plinit() then
// scanned PLplot's driver folder, re-read every driver description, reopened the svg driver and reloaded the fonts:
// about 10 % of `imualign report` for the 14 figures of a study (BENCHMARKS.md, "Round 2, fifth part"). plend1()
// ends this stream only and resets it to its initial state, so every figure is drawn exactly as before.
SvgPage::~SvgPage() {
  if (open_) plend1();
  std::error_code ec;
  std::filesystem::remove(path_, ec);
}

std::string SvgPage::finish(const std::string& id_prefix) {
  plend1();
  open_ = false;
  std::string svg = read_text_file(path_, path_.string());
  replace_all(svg, "id=\"", "id=\"" + id_prefix + "-");
  replace_all(svg, "url(#", "url(#" + id_prefix + "-");
  replace_all(svg, "href=\"#", "href=\"#" + id_prefix + "-");
  return svg;
}

void page_title(const std::string& title, double title_band) {
  plvpor(0, 1, 0, 1);
  plwind(0, 1, 0, 1);
  plschr(0, 1.0);
  plptex(0.5, 1.0 - 0.5 * title_band, 1, 0, 0.5, title.c_str());
}

void line(double x0, double y0, double x1, double y1) {
  const PLFLT x[2] = {x0, x1}, y[2] = {y0, y1};
  plline(2, x, y);
}

}  // namespace imualign::report::plot
