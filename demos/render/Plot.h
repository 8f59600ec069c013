#ifndef BULLETFEM_DEMOS_PLOT_H
#define BULLETFEM_DEMOS_PLOT_H

#include "Image.h"

#include <string>
#include <vector>

/// One line of a chart.
struct PlotSeries
{
	std::string m_label;       ///< legend text
	std::vector<double> m_y;   ///< values, one per x
	Rgb m_color{0.1f, 0.3f, 0.8f};
};

/// One chart panel: a title, axis labels and several series over a shared x.
struct PlotPanel
{
	std::string m_title;
	std::string m_xLabel, m_yLabel;
	std::vector<double> m_x;
	std::vector<PlotSeries> m_series;
	bool m_logY = false;       ///< log10 y axis (non-positive values are dropped)
};

/// A y or x axis tick: where it is and what it reads.
struct PlotTick
{
	double m_value;
	std::string m_label;
};

/// About five round ticks covering [lo, hi], labelled.
std::vector<PlotTick> plotTicks(double lo, double hi);

/// Where a panel's parts go (pixels, top-left origin): the plot area and the two text lines
/// above it (baselines and font sizes).
struct PlotPanelLayout
{
	int m_left, m_right, m_top, m_bottom; ///< plot area
	int m_titleX, m_titleBaseline, m_titleSize;
	int m_unitX, m_unitBaseline, m_unitSize; ///< the y axis unit label
};
PlotPanelLayout plotPanelLayout(int x0, int y0, int width, int height);

/// Draws panels in a grid (columns x rows) into an image: axes with tick labels, lines, legend.
void drawPlots(Image& image, const std::vector<PlotPanel>& panels, int columns);

/// A distinct colour for series i.
Rgb plotColor(int i);

#endif
