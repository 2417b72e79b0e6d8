#include "eval/figures.h"

#include "util/text.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

namespace plcr {

namespace {

constexpr const char* kSeriesColours[] = {"#4c72b0", "#dd8452", "#55a868", "#c44e52",
                                          "#8172b3", "#937860", "#da8bc3", "#8c8c8c"};

}  // namespace

std::string RateBarChartSvg(const std::string& title, const std::vector<std::string>& series,
                            const std::vector<std::string>& rows, const std::vector<std::vector<double>>& values) {
  const double bar = 18, gap = 22, left = 56, top = 40, plot_h = 240, bottom = 90;
  const double group = bar * std::max<size_t>(1, series.size()) + gap;
  const double width = left + group * rows.size() + 20 + 170, height = top + plot_h + bottom;
  std::string s = fmt::format(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0:.0f}\" height=\"{1:.0f}\" viewBox=\"0 0 {0:.0f} "
      "{1:.0f}\" font-family=\"sans-serif\" font-size=\"12\">\n"
      "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n"
      "<text x=\"{2:.0f}\" y=\"20\" font-size=\"14\">{3}</text>\n",
      width, height, left, EscapeMarkup(title));
  const double plot_w = group * rows.size();
  for (int tick = 0; tick <= 100; tick += 25) {
    const double y = top + plot_h * (1 - tick / 100.0);
    s += fmt::format(
        "<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{2:.1f}\" y2=\"{1:.1f}\" stroke=\"#dddddd\"/>\n"
        "<text x=\"{3:.1f}\" y=\"{4:.1f}\" text-anchor=\"end\">{5}%</text>\n",
        left, y, left + plot_w, left - 6, y + 4, tick);
  }
  for (size_t r = 0; r < rows.size(); ++r) {
    const double x0 = left + group * r + gap / 2;
    for (size_t m = 0; m < series.size(); ++m) {
      const double v = r < values.size() && m < values[r].size() ? values[r][m] : std::nan("");
      if (!std::isfinite(v)) continue;
      const double h = plot_h * std::clamp(v, 0.0, 1.0);
      s += fmt::format(
          "<rect class=\"bar\" data-row=\"{0}\" data-series=\"{1}\" data-value=\"{2:.4f}\" x=\"{3:.1f}\" "
          "y=\"{4:.1f}\" width=\"{5:.1f}\" height=\"{6:.1f}\" fill=\"{7}\"><title>{1}, {0}: {8:.1f}%</title></rect>\n",
          EscapeMarkup(rows[r]), EscapeMarkup(series[m]), v, x0 + bar * m, top + plot_h - h, bar - 2, h,
          kSeriesColours[m % std::size(kSeriesColours)], 100 * v);
    }
    const double label_x = x0 + bar * series.size() / 2, label_y = top + plot_h + 14;
    s += fmt::format(
        "<text x=\"{0:.1f}\" y=\"{1:.1f}\" text-anchor=\"end\" transform=\"rotate(-30 {0:.1f} {1:.1f})\">"
        "{2}</text>\n",
        label_x, label_y, EscapeMarkup(rows[r]));
  }
  s += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{2:.1f}\" y2=\"{1:.1f}\" stroke=\"#333333\"/>\n", left,
                   top + plot_h, left + plot_w);
  for (size_t m = 0; m < series.size(); ++m) {
    const double x = left + plot_w + 20, y = top + 16.0 * m;
    s += fmt::format(
        "<rect x=\"{0:.1f}\" y=\"{1:.1f}\" width=\"10\" height=\"10\" fill=\"{2}\"/>"
        "<text x=\"{3:.1f}\" y=\"{4:.1f}\">{5}</text>\n",
        x, y, kSeriesColours[m % std::size(kSeriesColours)], x + 14, y + 9, EscapeMarkup(series[m]));
  }
  return s + "</svg>\n";
}

std::vector<EvalFigure> EvalFigures(const EvalReport& report) {
  std::vector<EvalFigure> figures;
  std::vector<std::string> rows = report.categories;
  rows.push_back("mean of categories");
  std::vector<std::vector<double>> values;
  for (const std::string& c : rows) {
    std::vector<double>& row = values.emplace_back();
    for (const std::string& m : report.methods) {
      const CategoryFigures f = report.Figures(m, c == "mean of categories" ? "all" : c);
      row.push_back(f.poses > 0 ? f.rec_rate : std::numeric_limits<double>::quiet_NaN());
    }
  }
  const std::string rate_title = "Reconstruction rate per category (Table 2)";
  figures.push_back({"rate", rate_title, RateBarChartSvg(rate_title, report.methods, rows, values)});
  if (!report.noise_by_round.empty()) {
    std::vector<std::string> levels;
    std::vector<std::vector<double>> by_level;
    for (const double k : report.options.noise) {
      levels.push_back(fmt::format("k={}", k));
      std::vector<double>& row = by_level.emplace_back();
      for (const std::string& m : report.noise_methods) {
        const CategoryFigures f =
            k > 0 ? report.NoiseFigures(m, fmt::format("{}", k), "all") : report.Figures(m, "all");
        row.push_back(f.poses > 0 ? f.rec_rate : std::numeric_limits<double>::quiet_NaN());
      }
    }
    const std::string noise_title = "Mean reconstruction rate under 2D noise, std = k x box width (Table 3)";
    figures.push_back({"noise", noise_title, RateBarChartSvg(noise_title, report.noise_methods, levels, by_level)});
  }
  return figures;
}

std::string EvalFigurePath(const std::string& markdown_path, const std::string& suffix) {
  const std::filesystem::path p(markdown_path);
  return (p.parent_path() / (p.stem().string() + "-" + suffix + ".svg")).string();
}

std::string EvalFigureReferences(const std::vector<EvalFigure>& figures, const std::string& markdown_path) {
  std::string s;
  for (const EvalFigure& f : figures)
    s += fmt::format("\n![{}]({})\n", f.title,
                     std::filesystem::path(EvalFigurePath(markdown_path, f.suffix)).filename().string());
  return s;
}

}  // namespace plcr
