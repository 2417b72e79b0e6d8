// plcr eval's SVG figures (eval/figures.h): well-formed XML, one bar per row
// and method holding that row's rate, labels escaped.
#include "eval/figures.h"
#include "../common/synthetic_eval.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <regex>
#include <string>
#include <vector>

namespace plcr {
namespace {

// A small XML well-formedness check: every element closed in order,
// attributes quoted, only the five predefined entities (and &#N;).
// Returns "" or what is wrong.
std::string XmlProblem(const std::string& xml) {
  std::vector<std::string> open;
  const std::regex entity("&(amp|lt|gt|quot|apos|#[0-9]+);");
  const std::regex attributes("^(\\s+[A-Za-z_:][-A-Za-z0-9_:.]*=(\"[^\"<]*\"|'[^'<]*'))*\\s*/?$");
  size_t at = 0, elements = 0;
  while (at < xml.size()) {
    const size_t lt = xml.find('<', at);
    const std::string text = xml.substr(at, lt == std::string::npos ? std::string::npos : lt - at);
    for (size_t amp = text.find('&'); amp != std::string::npos; amp = text.find('&', amp + 1))
      if (!std::regex_search(text.substr(amp), entity, std::regex_constants::match_continuous))
        return "a bare & in text: " + text;
    if (lt == std::string::npos) break;
    const size_t gt = xml.find('>', lt);
    if (gt == std::string::npos) return "an unclosed tag";
    const std::string tag = xml.substr(lt + 1, gt - lt - 1);
    at = gt + 1;
    if (tag.rfind("?xml", 0) == 0) continue;
    if (tag.empty()) return "an empty tag";
    if (tag[0] == '/') {
      if (open.empty() || open.back() != tag.substr(1)) return "</" + tag.substr(1) + "> closes nothing open";
      open.pop_back();
      continue;
    }
    const size_t name_end = std::min(tag.find_first_of(" \t\n/"), tag.size());
    const std::string name = tag.substr(0, name_end), rest = tag.substr(name_end);
    if (!std::regex_match(rest, attributes)) return "bad attributes in <" + tag + ">";
    for (size_t amp = rest.find('&'); amp != std::string::npos; amp = rest.find('&', amp + 1))
      if (!std::regex_search(rest.substr(amp), entity, std::regex_constants::match_continuous))
        return "a bare & in <" + tag + ">";
    if (open.empty() && elements > 0) return "a second root element <" + name + ">";
    ++elements;
    if (tag.back() != '/') open.push_back(name);
  }
  if (!open.empty()) return "<" + open.back() + "> is not closed";
  return elements > 0 ? "" : "no element";
}

struct Bar {
  std::string row, series;
  double value = 0, height = 0;
};
std::vector<Bar> Bars(const std::string& svg) {
  const std::regex bar(
      "<rect class=\"bar\" data-row=\"([^\"]*)\" data-series=\"([^\"]*)\" data-value=\"([^\"]*)\" "
      "[^>]*height=\"([^\"]*)\"");
  std::vector<Bar> bars;
  for (std::sregex_iterator it(svg.begin(), svg.end(), bar), end; it != end; ++it)
    bars.push_back({(*it)[1], (*it)[2], std::stod((*it)[3]), std::stod((*it)[4])});
  return bars;
}

TEST(EvalFigures, TheXmlCheckerFindsWhatIsWrong) {
  EXPECT_EQ(XmlProblem("<a><b x=\"1\"/></a>"), "");
  EXPECT_NE(XmlProblem("<a><b></a></b>"), "");
  EXPECT_NE(XmlProblem("<a x=1></a>"), "");
  EXPECT_NE(XmlProblem("<a>R&D</a>"), "");
  EXPECT_NE(XmlProblem("<a>"), "");
}

TEST(EvalFigures, ABarPerRowAndSeriesWithItsValueAndEscapedLabels) {
  const std::vector<std::string> series = {"plcr", "a<b & \"c\""};
  const std::vector<std::string> rows = {"walking", "running", "R&D"};
  const std::vector<std::vector<double>> values = {{0.5, 0.25}, {1.0, std::nan("")}, {0.0, 0.75}};
  const std::string svg = RateBarChartSvg("rate <per> category", series, rows, values);
  EXPECT_EQ(XmlProblem(svg), "") << svg;
  const std::vector<Bar> bars = Bars(svg);
  ASSERT_EQ(bars.size(), 5u) << svg;  // the NaN draws none
  EXPECT_EQ(bars[0].row, "walking");
  EXPECT_EQ(bars[1].series, "a&lt;b &amp; &quot;c&quot;");
  EXPECT_EQ(bars[3].row, "R&amp;D");
  for (const Bar& b : bars) EXPECT_NEAR(b.height, 240 * b.value, 0.051) << b.row;
}

TEST(EvalFigures, TheReportsFiguresHoldItsRates) {
  const EvalReport report = RunEvaluation(test::SyntheticEvalSet(), test::SmallEvalOptions());
  const std::vector<EvalFigure> figures = EvalFigures(report);
  ASSERT_EQ(figures.size(), 2u);
  EXPECT_EQ(figures[0].suffix, "rate");
  EXPECT_EQ(XmlProblem(figures[0].svg), "");
  const std::vector<Bar> rate = Bars(figures[0].svg);
  ASSERT_EQ(rate.size(), (report.categories.size() + 1) * report.methods.size());
  for (size_t i = 0; i < rate.size(); ++i) {
    const size_t row = i / report.methods.size(), m = i % report.methods.size();
    const std::string category = row < report.categories.size() ? report.categories[row] : "all";
    EXPECT_EQ(rate[i].series, report.methods[m]);
    EXPECT_NEAR(rate[i].value, report.Figures(report.methods[m], category).rec_rate, 1e-4) << category;
  }
  EXPECT_EQ(figures[1].suffix, "noise");
  EXPECT_EQ(XmlProblem(figures[1].svg), "");
  const std::vector<Bar> noise = Bars(figures[1].svg);
  ASSERT_EQ(noise.size(), 2u);  // k = 0 and 0.05, one noise method
  EXPECT_EQ(noise[0].row, "k=0");
  EXPECT_NEAR(noise[0].value, report.Figures("sparse", "all").rec_rate, 1e-4);
  EXPECT_EQ(EvalFigurePath("out/eval.md", "rate"), "out/eval-rate.svg");
  EXPECT_NE(EvalFigureReferences(figures, "out/eval.md").find("](eval-noise.svg)"), std::string::npos);
}

}  // namespace
}  // namespace plcr
