#ifndef BT_FEM_PARALLEL_H
#define BT_FEM_PARALLEL_H

// Thread helpers of the solver. Every parallel loop either writes disjoint outputs (rows,
// nodes, aggregates, tets) or reduces over fixed chunks that do not depend on the
// thread count, so the results are bit-identical for any number of threads.

#include <Eigen/Core>
#include <algorithm>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace btFemParallel
{
/// Loops shorter than this run on one thread: a parallel region costs a few microseconds.
const int kMinParallelItems = 2048;
/// Entries per partial sum of a dot product (fixed, so the summation order never changes).
const Eigen::Index kDotChunk = 8192;

/// Threads to use for `items` work items with at most `requested` threads (0: all hardware threads).
inline int threadsFor(int requested, Eigen::Index items)
{
#ifdef _OPENMP
	if (items < kMinParallelItems) return 1;
	const int available = omp_get_num_procs();
	return requested <= 0 ? available : std::min(requested, available);
#else
	(void)requested;
	(void)items;
	return 1;
#endif
}

/// Calls body(begin, end) on contiguous ranges of [0, count) in parallel.
template <class Body>
void forRange(int threads, Eigen::Index count, const Body& body)
{
#ifdef _OPENMP
	if (threads > 1)
	{
#pragma omp parallel num_threads(threads)
		{
			const Eigen::Index t = omp_get_thread_num(), nt = omp_get_num_threads();
			body(count * t / nt, count * (t + 1) / nt);
		}
		return;
	}
#endif
	(void)threads;
	body(Eigen::Index(0), count);
}

/// Nodes per partial sum of the fused node loops (fixed, so the summation order never changes).
const Eigen::Index kNodeChunk = 2048;

/// Sum of body(first, last) over fixed chunks of `chunk` items covering [0, count): chunks split
/// over threads, partial sums added in chunk order, so the sum is the same for any thread count.
template <class Body>
double sumOverChunks(int threads, Eigen::Index count, Eigen::Index chunk, const Body& body)
{
	const Eigen::Index chunks = (count + chunk - 1) / chunk;
	if (chunks <= 1) return body(Eigen::Index(0), count);
	double partial[256];
	std::vector<double> heap;
	double* sums = partial;
	if (chunks > 256)
	{
		heap.resize(size_t(chunks));
		sums = heap.data();
	}
	forRange(threads, chunks, [&](Eigen::Index begin, Eigen::Index end) {
		for (Eigen::Index c = begin; c < end; ++c) sums[c] = body(c * chunk, std::min(count, (c + 1) * chunk));
	});
	double total = 0;
	for (Eigen::Index c = 0; c < chunks; ++c) total += sums[c];
	return total;
}

/// Sum of body(firstNode, lastNode) over fixed chunks of kNodeChunk nodes: a loop that updates
/// nodes and reduces over them in one pass gives the same sum for any thread count.
template <class Body>
double sumOverNodeChunks(int threads, Eigen::Index numNodes, const Body& body)
{
	return sumOverChunks(threads, numNodes, kNodeChunk, body);
}

/// a . b summed chunk by chunk in a fixed order.
inline double dot(int threads, const Eigen::VectorXd& a, const Eigen::VectorXd& b)
{
	return sumOverChunks(threads, a.size(), kDotChunk,
						 [&](Eigen::Index first, Eigen::Index last) { return a.segment(first, last - first).dot(b.segment(first, last - first)); });
}
}  // namespace btFemParallel

#endif
