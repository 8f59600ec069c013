#ifndef BT_FEM_STAGE_TIMER_H
#define BT_FEM_STAGE_TIMER_H

#include <chrono>

/// Adds the wall time of its scope to one of btFemContactStats' stage seconds (issue 33's
/// profile: where a substep's time goes). Two clock reads per scope: tens of nanoseconds against
/// stages of microseconds and more, so it is always on.
class btFemStageTimer
{
public:
	explicit btFemStageTimer(double& seconds) : m_seconds(seconds), m_start(std::chrono::steady_clock::now()) {}
	~btFemStageTimer() { m_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count(); }
	btFemStageTimer(const btFemStageTimer&) = delete;
	btFemStageTimer& operator=(const btFemStageTimer&) = delete;

private:
	double& m_seconds;
	std::chrono::steady_clock::time_point m_start;
};

#endif
