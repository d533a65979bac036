// Ctrl-C and SIGTERM for the commands that stop between units of work (commands.h: cancelOnSignal).
#include "commands.h"

#include <csignal>

namespace galaxyvdb {

namespace {
std::atomic<bool> gStop{false};
extern "C" void onStopSignal(int) { gStop.store(true); }
} // namespace

const std::atomic<bool>& cancelOnSignal()
{
    std::signal(SIGINT, onStopSignal);
    std::signal(SIGTERM, onStopSignal);
    return gStop;
}

} // namespace galaxyvdb
