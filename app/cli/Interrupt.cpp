#include "Interrupt.h"

#include <csignal>

namespace volclip::app {

namespace {

volatile std::sig_atomic_t gInterrupted = 0;

void onInterrupt(int signal)
{
    // A second one (a step takes long): the process ends at once; temporaries are left to the
    // system.
    if (gInterrupted != 0) {
        std::signal(signal, SIG_DFL);
        std::raise(signal);
        return;
    }
    gInterrupted = signal;
}

} // namespace

InterruptGuard::InterruptGuard()
{
    gInterrupted = 0;
    previousInt_ = std::signal(SIGINT, onInterrupt);
    previousTerm_ = std::signal(SIGTERM, onInterrupt);
}

InterruptGuard::~InterruptGuard()
{
    std::signal(SIGINT, previousInt_);
    std::signal(SIGTERM, previousTerm_);
}

int interruptSignal()
{
    return int(gInterrupted);
}

} // namespace volclip::app
