#pragma once
/// @file
/// `musashi/muscle_command` → the plant's winch targets, matched by muscle name. No DDS: the
/// node passes the message's sequences in.

#include <optional>
#include <span>
#include <string>

#include "ddc/plant/params.hpp"

namespace ddc::plant_sim {

/// Orders the lengths of a command by plant::kMuscleNames into @p out [m] (free winch lengths).
/// Every plant muscle must appear exactly once, with a finite length > 0; names may come in any
/// order. @p out is written only on success.
/// @return nullopt when accepted, else why it was rejected ("unknown muscle 'x'", "soleus:
///         length nan m is not finite", "3 names but 2 lengths", "missing gastrocnemius", ...).
std::optional<std::string> match_muscle_command(std::span<const std::string> names, std::span<const double> lengths_m,
                                                plant::PerMuscle& out);

}  // namespace ddc::plant_sim
