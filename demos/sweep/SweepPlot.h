#ifndef BULLETFEM_DEMOS_SWEEP_PLOT_H
#define BULLETFEM_DEMOS_SWEEP_PLOT_H

// DIR/summary.png with the project's own 2D drawing (demos/render: Image, drawPlots), headless.
//   one varied parameter:   success rate against it, with its 95 % Wilson band (drawPlots);
//   two or more:            a success map of the first two, one cell per group pair, coloured
//                           red (0) to green (1) by success rate and labelled "s/n".
#include "SweepCollect.h"

#include <string>
#include <vector>

void writeSweepPlot(const std::string& path, const std::vector<std::string>& parameters, const std::vector<SweepOutcome>& outcomes);

#endif
