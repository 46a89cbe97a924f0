/// End-to-end tests of `sylva expand`: the binary runs as a user would run it, and each test
/// checks its stdout, stderr and exit code separately.

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <gtest/gtest.h>

extern char** environ;

namespace {

namespace fs = std::filesystem;

/// What a finished process left behind.
struct RunResult {
    int exitCode = -1;  ///< exit status, or 128 + signal number when killed by a signal
    std::string out;    ///< everything written to stdout
    std::string err;    ///< everything written to stderr
};

/// Runs `program args...` with stdin from /dev/null and collects stdout and stderr apart.
RunResult run(const std::string& program, const std::vector<std::string>& args) {
    RunResult result;
    int outPipe[2], errPipe[2];
    if (pipe2(outPipe, O_CLOEXEC) != 0 || pipe2(errPipe, O_CLOEXEC) != 0) {
        ADD_FAILURE() << "pipe2: " << std::strerror(errno);
        return result;
    }
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_adddup2(&actions, outPipe[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&actions, errPipe[1], STDERR_FILENO);

    std::vector<std::string> argvStrings;
    argvStrings.push_back(program);
    argvStrings.insert(argvStrings.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : argvStrings) argv.push_back(a.data());
    argv.push_back(nullptr);

    pid_t pid = -1;
    const int spawnError =
        posix_spawn(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    close(outPipe[1]);
    close(errPipe[1]);
    if (spawnError != 0) {
        close(outPipe[0]);
        close(errPipe[0]);
        ADD_FAILURE() << "posix_spawn " << program << ": " << std::strerror(spawnError);
        return result;
    }

    // Read both pipes together, so that a child filling one of them never blocks.
    pollfd fds[2] = {{outPipe[0], POLLIN, 0}, {errPipe[0], POLLIN, 0}};
    std::string* sinks[2] = {&result.out, &result.err};
    int remaining = 2;
    char buffer[65536];
    while (remaining > 0) {
        if (poll(fds, 2, -1) < 0) {
            if (errno == EINTR) continue;
            ADD_FAILURE() << "poll: " << std::strerror(errno);
            break;
        }
        for (int i = 0; i < 2; ++i) {
            if (fds[i].fd < 0 || fds[i].revents == 0) continue;
            const ssize_t n = read(fds[i].fd, buffer, sizeof buffer);
            if (n > 0) {
                sinks[i]->append(buffer, static_cast<size_t>(n));
            } else if (n == 0 || errno != EINTR) {
                close(fds[i].fd);
                fds[i].fd = -1;
                --remaining;
            }
        }
    }
    for (pollfd& f : fds) {
        if (f.fd >= 0) close(f.fd);
    }

    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (WIFEXITED(status)) {
        result.exitCode = WEXITSTATUS(status);
    } else if (WIFSIGNALED(status)) {
        result.exitCode = 128 + WTERMSIG(status);
    }
    return result;
}

/// Runs the sylva binary under test.
RunResult sylva(const std::vector<std::string>& args) { return run(SYLVA_BIN, args); }

/// Splits text into lines; a final newline does not start another line.
std::vector<std::string> lines(std::string_view text) {
    std::vector<std::string> result;
    size_t start = 0;
    while (start < text.size()) {
        size_t end = text.find('\n', start);
        if (end == std::string_view::npos) end = text.size();
        result.emplace_back(text.substr(start, end - start));
        start = end + 1;
    }
    return result;
}

/// Lower-case copy, for wording checks that should not depend on capitals.
std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

/// Each test gets a fresh directory for its grammar files, removed afterwards.
class ExpandCli : public ::testing::Test {
protected:
    void SetUp() override {
        std::string pattern = (fs::temp_directory_path() / "sylva-cli-test-XXXXXX").string();
        ASSERT_NE(mkdtemp(pattern.data()), nullptr) << std::strerror(errno);
        dir_ = pattern;
    }
    void TearDown() override {
        std::error_code ec;
        fs::remove_all(dir_, ec);
    }
    /// Writes `text` to a file named `name` in the test's directory and returns its path.
    std::string write(const std::string& name, const std::string& text) {
        const fs::path path = dir_ / name;
        std::ofstream(path, std::ios::binary) << text;
        return path.string();
    }
    fs::path dir_;
};

TEST_F(ExpandCli, PrintsTheDerivedStringAsText) {
    const std::string file =
        write("koch.lsys", "derivation length: 2\naxiom: F\nF --> F+F\n");
    const RunResult r = sylva({"expand", file});
    EXPECT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(r.out, "F+F+F+F\n");
}

TEST_F(ExpandCli, StepsOptionOverridesTheDerivationLength) {
    const std::string file =
        write("koch.lsys", "derivation length: 2\naxiom: F\nF --> F+F\n");
    const RunResult r = sylva({"expand", file, "-n", "1"});
    EXPECT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(r.out, "F+F\n");
}

TEST_F(ExpandCli, JsonFormatListsSymbolsAndParameters) {
    const std::string file = write("params.lsys", "axiom: A(1,0.5)B\n");
    const RunResult r = sylva({"expand", file, "-n", "0", "--format", "json"});
    EXPECT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(r.out, "[{\"sym\":\"A\",\"params\":[1,0.5]},{\"sym\":\"B\",\"params\":[]}]\n");
}

TEST_F(ExpandCli, MisspelledKeywordIsAnErrorWithPositionAndExitCode2) {
    const std::string file =
        write("typo.lsys", "derivaton length: 3\naxiom: F\nF --> FF\n");
    const RunResult r = sylva({"expand", file});
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_NE(r.err.find(file + ":1:1: error:"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("derivation length"), std::string::npos) << r.err;
    // The offending line and a caret under the column follow the message.
    EXPECT_NE(r.err.find("derivaton length: 3"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find('^'), std::string::npos) << r.err;
}

TEST_F(ExpandCli, MaxModulesLimitStopsTheDerivationWithExitCode1) {
    const std::string file =
        write("grow.lsys", "derivation length: 10\naxiom: F\nF --> FF\n");
    const RunResult r = sylva({"expand", file, "--max-modules", "10"});
    EXPECT_EQ(r.exitCode, 1) << r.err;
    EXPECT_EQ(r.out, "");
    const std::string err = lower(r.err);
    EXPECT_NE(err.find("10"), std::string::npos) << r.err;
    EXPECT_TRUE(err.find("limit") != std::string::npos ||
                err.find("max-modules") != std::string::npos ||
                err.find("maximum") != std::string::npos)
        << "stderr does not mention the limit: " << r.err;
}

TEST_F(ExpandCli, AllStepsPrintsOneLinePerStepFromTheAxiomOn) {
    const std::string file =
        write("koch.lsys", "derivation length: 2\naxiom: F\nF --> F+F\n");
    const RunResult r = sylva({"expand", file, "-n", "3", "--all-steps"});
    EXPECT_EQ(r.exitCode, 0) << r.err;
    const std::vector<std::string> expected = {"F", "F+F", "F+F+F+F", "F+F+F+F+F+F+F+F"};
    EXPECT_EQ(lines(r.out), expected) << r.out;
    EXPECT_TRUE(!r.out.empty() && r.out.back() == '\n');
}

TEST_F(ExpandCli, MissingFileIsAnErrorNamingTheFile) {
    const std::string file = (dir_ / "no_such_grammar.lsys").string();
    const RunResult r = sylva({"expand", file});
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_NE(r.err.find("no_such_grammar.lsys"), std::string::npos) << r.err;
}

}  // namespace
