#pragma once
/// The sylva program's commands. Each returns the process exit status.

#include <CLI/CLI.hpp>

namespace sylva::studio {

/// Exit statuses shared by all commands.
inline constexpr int kExitOk = 0;
inline constexpr int kExitRuntime = 1;  ///< a limit or an evaluation error while running
inline constexpr int kExitInput = 2;    ///< bad input: grammar errors, bad options, missing files

/// Registers `sylva expand` on `app`; `run` is set to the function that executes it.
void addExpandCommand(CLI::App& app, std::function<int()>& run);
/// Registers `sylva mesh` on `app`; `run` is set to the function that executes it.
void addMeshCommand(CLI::App& app, std::function<int()>& run);
/// Registers `sylva render` on `app`; `run` is set to the function that executes it.
void addRenderCommand(CLI::App& app, std::function<int()>& run);

}  // namespace sylva::studio
