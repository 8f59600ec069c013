#include "Plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace
{
const Rgb kInk{0.15f, 0.15f, 0.15f}, kGrid{0.88f, 0.88f, 0.88f};

/// v with `digits` significant digits: exponent notation for very small and large magnitudes.
std::string formatTick(double v, int digits)
{
	char text[48];
	if (v != 0 && (std::abs(v) < 1e-2 || std::abs(v) >= 1e4))
		std::snprintf(text, sizeof text, "%.*e", digits - 1, v);
	else
		std::snprintf(text, sizeof text, "%.*g", digits, v);
	return text;
}

/// Labels that tell every tick apart and read back as their values (within 1 % of a step):
/// ticks 1e-7 apart around 1 need nine digits, where three would print "1" for all of them.
std::vector<std::string> tickLabels(const std::vector<double>& values)
{
	const double step = values.size() > 1 ? values[1] - values[0] : 0;
	std::vector<std::string> labels;
	for (int digits = 2; digits <= 17; ++digits)
	{
		labels.clear();
		bool readable = true;
		for (double v : values)
		{
			labels.push_back(formatTick(v, digits));
			readable = readable && std::abs(std::strtod(labels.back().c_str(), nullptr) - v) <= 0.01 * step;
			readable = readable && (labels.size() < 2 || labels[labels.size() - 2] != labels.back());
		}
		if (readable) break;
	}
	return labels;
}

/// About five round tick values covering [lo, hi].
std::vector<double> tickValues(double lo, double hi)
{
	const double span = hi - lo;
	const double raw = span / 5, magnitude = std::pow(10.0, std::floor(std::log10(raw)));
	const double step = magnitude * (raw / magnitude < 2 ? 2 : raw / magnitude < 5 ? 5 : 10);
	std::vector<double> out;
	for (double t = std::ceil(lo / step) * step; t <= hi + 1e-9 * span; t += step) out.push_back(std::abs(t) < 1e-12 * span ? 0 : t);
	return out;
}

void drawPanel(Image& image, const PlotPanel& panel, int x0, int y0, int width, int height)
{
	const PlotPanelLayout layout = plotPanelLayout(x0, y0, width, height);
	const int left = layout.m_left, right = layout.m_right, top = layout.m_top, bottom = layout.m_bottom;
	image.drawText(layout.m_titleX, layout.m_titleBaseline, panel.m_title, kInk, layout.m_titleSize);
	if (panel.m_x.empty() || right <= left || bottom <= top) return;
	auto transform = [&](double v) { return panel.m_logY ? std::log10(v) : v; };
	double xlo = panel.m_x.front(), xhi = panel.m_x.back(), ylo = 1e300, yhi = -1e300;
	for (const PlotSeries& s : panel.m_series)
		for (double v : s.m_y)
			if (std::isfinite(v) && (!panel.m_logY || v > 0))
			{
				ylo = std::min(ylo, transform(v));
				yhi = std::max(yhi, transform(v));
			}
	if (ylo > yhi) ylo = 0, yhi = 1;
	if (yhi - ylo < 1e-12 * std::max(1.0, std::abs(yhi))) ylo -= 0.5, yhi += 0.5;
	const double pad = 0.05 * (yhi - ylo);
	ylo -= pad;
	yhi += pad;
	if (xhi <= xlo) xhi = xlo + 1;
	auto px = [&](double x) { return float(left + (x - xlo) / (xhi - xlo) * (right - left)); };
	auto py = [&](double y) { return float(bottom - (y - ylo) / (yhi - ylo) * (bottom - top)); };
	for (const PlotTick& tick : plotTicks(ylo, yhi))
	{
		image.drawLine(float(left), py(tick.m_value), float(right), py(tick.m_value), kGrid, 1);
		const std::string label = panel.m_logY ? "1e" + tick.m_label : tick.m_label;
		image.drawText(left - 6 - Image::textWidth(label, 11), int(py(tick.m_value)) + 4, label, kInk, 11);
	}
	for (const PlotTick& tick : plotTicks(xlo, xhi))
	{
		image.drawLine(px(tick.m_value), float(bottom), px(tick.m_value), float(bottom + 4), kInk, 1);
		image.drawText(int(px(tick.m_value)) - Image::textWidth(tick.m_label, 11) / 2, bottom + 17, tick.m_label, kInk, 11);
	}
	image.drawLine(float(left), float(bottom), float(right), float(bottom), kInk, 1.2f);
	image.drawLine(float(left), float(top), float(left), float(bottom), kInk, 1.2f);
	image.drawText((left + right) / 2 - Image::textWidth(panel.m_xLabel, 12) / 2, bottom + 34, panel.m_xLabel, kInk, 12);
	image.drawText(layout.m_unitX, layout.m_unitBaseline, panel.m_yLabel, kInk, layout.m_unitSize);
	int legendY = top + 14;
	for (const PlotSeries& s : panel.m_series)
	{
		for (size_t i = 1; i < std::min(s.m_y.size(), panel.m_x.size()); ++i)
		{
			const double a = s.m_y[i - 1], b = s.m_y[i];
			if (!std::isfinite(a) || !std::isfinite(b) || (panel.m_logY && (a <= 0 || b <= 0))) continue;
			image.drawLine(px(panel.m_x[i - 1]), py(transform(a)), px(panel.m_x[i]), py(transform(b)), s.m_color, 1.8f);
		}
		image.drawLine(float(right - 130), float(legendY - 4), float(right - 110), float(legendY - 4), s.m_color, 3);
		image.drawText(right - 104, legendY, s.m_label, kInk, 11);
		legendY += 15;
	}
}
}  // namespace

std::vector<PlotTick> plotTicks(double lo, double hi)
{
	const std::vector<double> values = tickValues(lo, hi);
	const std::vector<std::string> labels = tickLabels(values);
	std::vector<PlotTick> out;
	for (size_t i = 0; i < values.size(); ++i) out.push_back({values[i], labels[i]});
	return out;
}

PlotPanelLayout plotPanelLayout(int x0, int y0, int width, int height)
{
	PlotPanelLayout l;
	l.m_left = x0 + 70;
	l.m_right = x0 + width - 15;
	l.m_top = y0 + 48;  // room for the title and, below it, the unit label
	l.m_bottom = y0 + height - 42;
	l.m_titleX = x0 + 10;
	l.m_titleBaseline = y0 + 20;
	l.m_titleSize = 15;
	l.m_unitX = x0 + 8;
	l.m_unitBaseline = y0 + 40;  // under the title (baseline y0 + 20, 15 px): they used to overlap
	l.m_unitSize = 11;
	return l;
}

Rgb plotColor(int i)
{
	static const Rgb palette[] = {{0.12f, 0.47f, 0.71f}, {0.84f, 0.15f, 0.16f}, {0.17f, 0.63f, 0.17f}, {1.0f, 0.5f, 0.05f},
								  {0.58f, 0.4f, 0.74f},  {0.55f, 0.34f, 0.29f}, {0.89f, 0.47f, 0.76f}, {0.5f, 0.5f, 0.5f}};
	return palette[size_t(i) % 8];
}

void drawPlots(Image& image, const std::vector<PlotPanel>& panels, int columns)
{
	columns = std::max(1, columns);
	const int rows = int(panels.size() + size_t(columns) - 1) / columns;
	const int width = image.width() / columns, height = rows > 0 ? image.height() / rows : image.height();
	for (size_t i = 0; i < panels.size(); ++i) drawPanel(image, panels[i], int(i) % columns * width, int(i) / columns * height, width, height);
}
