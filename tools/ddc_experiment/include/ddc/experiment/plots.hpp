#pragma once
/// @file
/// Figures like the paper's: speed with target and bands, and ankle command and measured
/// angle over time, per run, plus an overview — drawn by Debian's gnuplot (pngcairo).

#include <string>

#include "ddc/experiment/protocol.hpp"

namespace ddc::experiment {

/// The gnuplot script for @p result's runs, reading the <run>_frames.csv files that
/// run_experiment wrote into the output directory (the script changes to @p out_dir) and
/// writing plots/<run>.png, plots/exploration.png and plots/overview.png there.
std::string plot_script(const ExperimentResult& result, const ExperimentConfig& config,
                        const std::string& out_dir);

/// Writes @p out_dir/plots/plots.gp and runs `gnuplot` on it.
/// @return false (after writing the script) if gnuplot is not installed.
/// @throws OutputError if the script cannot be written or gnuplot fails.
bool write_plots(const ExperimentResult& result, const ExperimentConfig& config,
                 const std::string& out_dir);

}  // namespace ddc::experiment
