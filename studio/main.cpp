// The sylva program: procedural plant growth from L-system grammar files.

#include <cstdio>
#include <functional>

#include "studio/commands.h"

int main(int argc, char** argv) {
    CLI::App app{"sylva: procedural plant growth and animation from L-system grammars"};
    app.set_version_flag("--version", "sylva 0.1.0");
    app.require_subcommand(1);
    std::function<int()> run;
    sylva::studio::addExpandCommand(app, run);
    sylva::studio::addMeshCommand(app, run);
    sylva::studio::addRenderCommand(app, run);
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        app.exit(e);
        return sylva::studio::kExitInput;
    }
    return run ? run() : sylva::studio::kExitInput;
}
