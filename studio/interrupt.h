#pragma once
/// SIGINT and SIGTERM for the commands that write files (`sylva mesh`, `sylva render`): the
/// program ends within a fraction of a second in any stage, with every temporary removed
/// (turtle::abandonOutputFilesForExit), a message, and exit status 128 + the signal (130 for
/// SIGINT, 143 for SIGTERM). Long stages check between steps (exitIfInterrupted) and end at
/// once; a stage that cannot check (one refinement, one file being written) is ended by a
/// watchdog thread a short grace time after the signal.

#include <string>

namespace sylva::studio {

/// Installs the handlers and the watchdog; `output` names the file in the message
/// ("OUTPUT: error: interrupted by SIGINT; nothing written"). Calling it again changes the
/// name only.
void catchInterrupts(const std::string& output);

/// True once SIGINT or SIGTERM has arrived.
bool interrupted();

/// Ends the program as described above if a signal has arrived; otherwise returns.
void exitIfInterrupted();

}  // namespace sylva::studio
