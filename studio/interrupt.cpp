#include "studio/interrupt.h"

#include <fmt/format.h>
#include <semaphore.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <thread>

#include "turtle/atomic_file.h"

namespace sylva::studio {

namespace {

// Time a stage gets to notice the signal itself before the watchdog ends the program.
constexpr auto kGrace = std::chrono::milliseconds(200);

std::atomic<int> gSignal{0};
static_assert(std::atomic<int>::is_always_lock_free);
sem_t gWake;
std::string gOutput;

// The only work done in the handler: both are async-signal-safe.
extern "C" void onSignal(int sig) {
    int none = 0;
    gSignal.compare_exchange_strong(none, sig);
    sem_post(&gWake);
}

[[noreturn]] void exitNow() {
    const int sig = gSignal.load();
    // Waits for a commit in progress, then removes every temporary; no file is created or
    // renamed after it.
    turtle::abandonOutputFilesForExit();
    std::fputs(fmt::format("{}: error: interrupted by {}; nothing written\n", gOutput,
                           sig == SIGTERM ? "SIGTERM" : "SIGINT")
                   .c_str(),
               stderr);
    _exit(128 + sig);
}

}  // namespace

void catchInterrupts(const std::string& output) {
    gOutput = output;
    // A second call (render learns its output's name from the scene file) renames only.
    static bool installed = false;
    if (installed) return;
    installed = true;
    sem_init(&gWake, 0, 0);
    std::thread([] {
        while (sem_wait(&gWake) != 0) {
        }
        std::this_thread::sleep_for(kGrace);
        exitNow();
    }).detach();
    struct sigaction action {};
    action.sa_handler = onSignal;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
}

bool interrupted() { return gSignal.load() != 0; }

void exitIfInterrupted() {
    if (interrupted()) exitNow();
}

}  // namespace sylva::studio
