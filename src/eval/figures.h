// plcr eval's tables as SVG figures beside its Markdown (--markdown F.md:
// F-rate.svg, the reconstruction rate per category and method; with --noise,
// F-noise.svg, the mean rate per noise level and method), referenced from F.md.
#pragma once

#include "eval/protocol.h"

#include <string>
#include <vector>

namespace plcr {

// A grouped bar chart of rates in [0, 1]: a group per row, a bar per series in
// each (a <rect class="bar"> with a <title> saying series, row and value); a
// NaN value draws no bar. values[row][series]. Labels are XML-escaped.
std::string RateBarChartSvg(const std::string& title, const std::vector<std::string>& series,
                            const std::vector<std::string>& rows, const std::vector<std::vector<double>>& values);

struct EvalFigure {
  std::string suffix;  // "rate", "noise": the file is <markdown stem>-<suffix>.svg
  std::string title;
  std::string svg;
};
// The report's figures: the rate per category (and the mean of categories),
// and with noise levels the mean rate per level k (k = 0: noiseless).
std::vector<EvalFigure> EvalFigures(const EvalReport& report);
// dir/name.md -> dir/name-<suffix>.svg
std::string EvalFigurePath(const std::string& markdown_path, const std::string& suffix);
// The Markdown that shows the figures (relative names: they sit beside it).
std::string EvalFigureReferences(const std::vector<EvalFigure>& figures, const std::string& markdown_path);

}  // namespace plcr
