#ifndef BT_FEM_BARRIER_H
#define BT_FEM_BARRIER_H

// The IPC log barrier (Li et al. 2020) on an unsigned distance d with activation distance dhat:
//   b(d) = -(d - dhat)^2 ln(d / dhat)  for 0 < d < dhat, 0 beyond.
// C2 at dhat, infinite at 0: a minimisation that keeps every iterate's d > 0 never lets the pair
// touch, whatever the forces. b' < 0 and b'' > 0 inside the band.

#include <cmath>
#include <limits>

namespace btFemBarrier
{
inline double value(double d, double dhat)
{
	if (d >= dhat) return 0;
	if (!(d > 0)) return std::numeric_limits<double>::infinity();
	const double e = d - dhat;
	return -e * e * std::log(d / dhat);
}

inline double first(double d, double dhat)
{
	if (d >= dhat || !(d > 0)) return 0;
	const double e = d - dhat;
	return -2 * e * std::log(d / dhat) - e * e / d;
}

inline double second(double d, double dhat)
{
	if (d >= dhat || !(d > 0)) return 0;
	const double e = d - dhat;
	return -2 * std::log(d / dhat) - 4 * e / d + e * e / (d * d);
}
}  // namespace btFemBarrier

#endif
