#pragma once
/// @file
/// Figures like the paper's: speed with target and bands, and ankle command and measured
/// angle over time, per run, plus an overview — drawn by Debian's gnuplot (pngcairo).

#include <string>

#include "ddc/experiment/family.hpp"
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

/// The family figure's data: for the (target, band) pair, one CSV line per plant (in the
/// family's order) with each configuration's worst-of-seeds T_conv [s] — @p never_s where
/// some seed never converged — under a header `plant,<config>,...`. With @p band_index
/// = std::nullopt the column is each configuration's worst overshoot [%] instead.
std::string family_plot_data(const FamilyResult& result, double target_kmh,
                             std::optional<std::size_t> band_index, double never_s);

/// Writes plots/family_<target>kmh_<band>.csv and plots/family_overshoot.csv, the script
/// plots/family.gp and runs gnuplot on it: plots/family.png, one panel of clustered bars
/// per (target, band) plus one of the overshoot, so every plant's configurations compare
/// at a glance. @return false (after writing the data and script) if gnuplot is missing.
/// @throws OutputError if a file cannot be written or gnuplot fails.
bool write_family_plots(const FamilyResult& result, const std::vector<double>& targets_kmh,
                        double never_s, const std::string& out_dir);

}  // namespace ddc::experiment
