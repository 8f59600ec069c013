#ifndef BULLETFEM_DEMOS_FEMPLAN_OPTIONS_H
#define BULLETFEM_DEMOS_FEMPLAN_OPTIONS_H

// Checks shared by femplan's subcommands, on top of CLI11's typed parsing.
#include <CLI/CLI.hpp>

#include <cmath>
#include <string>

/// A positive, finite number (a length, a duration). CLI11's PositiveNumber lets "nan" through
/// (every comparison with NaN is false), and a run of NaN seconds would silently use the scene's.
inline CLI::Validator femplanPositive(const std::string& what)
{
	return CLI::Validator(
		[what](std::string& input) {
			double value = 0;
			if (!CLI::detail::lexical_cast(input, value) || !std::isfinite(value) || value <= 0)
				return "expected a positive, finite " + what + ", got '" + input + "'";
			return std::string();
		},
		"> 0");
}

#endif
