#include "SweepPlot.h"

#include "render/Image.h"
#include "render/Plot.h"

#include <algorithm>
#include <cstdio>

namespace
{
const Rgb kInk{0.15f, 0.15f, 0.15f};

/// Short labels (3 significant digits): a bin of random draws would print 10 digits a bound.
std::string shortNumber(double v)
{
	char text[32];
	std::snprintf(text, sizeof text, "%.3g", v);
	return text;
}

std::string groupLabel(const SweepGroup& g) { return g.m_bin ? shortNumber(g.m_lo) + " - " + shortNumber(g.m_hi) : sweepNumber(g.m_lo); }

/// Red at 0 through yellow to green at 1.
Rgb rateColor(double rate)
{
	const Rgb red{0.86f, 0.27f, 0.22f}, yellow{0.96f, 0.84f, 0.3f}, green{0.3f, 0.72f, 0.36f};
	const float t = float(std::clamp(rate, 0.0, 1.0));
	const Rgb a = t < 0.5f ? red : yellow, b = t < 0.5f ? yellow : green;
	const float u = t < 0.5f ? 2 * t : 2 * t - 1;
	return {a.r + (b.r - a.r) * u, a.g + (b.g - a.g) * u, a.b + (b.b - a.b) * u};
}

struct Cell
{
	int m_successes = 0, m_n = 0;
};

void drawSuccessLine(const std::string& path, const std::string& parameter, const std::vector<SweepGroup>& groups, const std::vector<SweepOutcome>& outcomes)
{
	PlotPanel panel{"Success rate against " + parameter + " (95 % Wilson interval)", parameter, "success rate", {}, {}, false};
	PlotSeries rate{"success rate", {}, plotColor(0)}, lo{"Wilson 95 % low", {}, plotColor(7)}, hi{"Wilson 95 % high", {}, plotColor(7)};
	for (size_t g = 0; g < groups.size(); ++g)
	{
		Cell c;
		for (const SweepOutcome& o : outcomes)
			if (SweepGroup::find(groups, o.m_values[0]) == g) ++c.m_n, c.m_successes += o.success();
		const auto [l, h] = wilsonInterval(c.m_successes, c.m_n);
		panel.m_x.push_back(0.5 * (groups[g].m_lo + groups[g].m_hi));
		rate.m_y.push_back(c.m_n ? double(c.m_successes) / c.m_n : 0.0);
		lo.m_y.push_back(l);
		hi.m_y.push_back(h);
	}
	panel.m_series = {rate, lo, hi};
	Image image(1000, 600);
	drawPlots(image, {panel}, 1);
	image.writePng(path);
}

void drawSuccessMap(const std::string& path, const std::vector<std::string>& parameters, const std::vector<std::vector<SweepGroup>>& groups,
					const std::vector<SweepOutcome>& outcomes)
{
	const std::vector<SweepGroup>& rows = groups[0];
	const std::vector<SweepGroup>& columns = groups[1];
	std::vector<std::vector<Cell>> cells(rows.size(), std::vector<Cell>(columns.size()));
	for (const SweepOutcome& o : outcomes)
	{
		const size_t r = SweepGroup::find(rows, o.m_values[0]), c = SweepGroup::find(columns, o.m_values[1]);
		if (r >= rows.size() || c >= columns.size()) continue;
		++cells[r][c].m_n;
		cells[r][c].m_successes += o.success();
	}
	const int left = 200, top = 90, right = 60, bottom = 110;
	Image image(1100, 800);
	const int cellW = (image.width() - left - right) / int(columns.size()), cellH = (image.height() - top - bottom) / int(rows.size());
	image.drawText(20, 28, "Success map (cell: successes / runs; colour: success rate, red 0 - yellow 0.5 - green 1, grey: no run)", kInk, 15);
	image.drawText(20, 50, "rows: " + parameters[0] + ";  columns: " + parameters[1], kInk, 13);
	for (size_t r = 0; r < rows.size(); ++r)
		for (size_t c = 0; c < columns.size(); ++c)
		{
			const int x0 = left + int(c) * cellW, y0 = top + int(r) * cellH;
			const Cell& cell = cells[r][c];
			image.fillRect(x0 + 1, y0 + 1, x0 + cellW - 1, y0 + cellH - 1, cell.m_n ? rateColor(double(cell.m_successes) / cell.m_n) : Rgb{0.8f, 0.8f, 0.8f});
			const std::string text = std::to_string(cell.m_successes) + "/" + std::to_string(cell.m_n);
			const int size = std::clamp(cellH / 4, 9, 18);
			image.drawText(x0 + cellW / 2 - Image::textWidth(text, size) / 2, y0 + cellH / 2 + size / 3, text, kInk, size);
		}
	for (size_t r = 0; r < rows.size(); ++r)
	{
		const std::string label = groupLabel(rows[r]);
		image.drawText(left - 10 - Image::textWidth(label, 12), top + int(r) * cellH + cellH / 2 + 4, label, kInk, 12);
	}
	for (size_t c = 0; c < columns.size(); ++c)
	{
		const std::string label = groupLabel(columns[c]);
		image.drawText(left + int(c) * cellW + cellW / 2 - Image::textWidth(label, 12) / 2, top + int(rows.size()) * cellH + 20, label, kInk, 12);
	}
	image.drawText(left, image.height() - 40, parameters[1] + " (columns)", kInk, 14);
	image.drawText(20, top - 10, parameters[0] + " (rows)", kInk, 14);
	image.writePng(path);
}
}  // namespace

void writeSweepPlot(const std::string& path, const std::vector<std::string>& parameters, const std::vector<SweepOutcome>& outcomes)
{
	if (parameters.empty() || outcomes.empty()) return;
	const std::vector<std::vector<SweepGroup>> groups = sweepGroups(parameters, outcomes);
	if (parameters.size() == 1) drawSuccessLine(path, parameters[0], groups[0], outcomes);
	else drawSuccessMap(path, parameters, groups, outcomes);
}
