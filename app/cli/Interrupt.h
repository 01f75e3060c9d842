#pragma once

namespace volclip::app {

/// While one lives, SIGINT (Ctrl-C) and SIGTERM are remembered (interruptSignal()) instead of
/// ending the process, so that a long command stops between two steps and leaves no file half
/// written; a second signal ends the process at once, as it would without the guard.
class InterruptGuard {
public:
    InterruptGuard();
    ~InterruptGuard();
    InterruptGuard(const InterruptGuard&) = delete;
    InterruptGuard& operator=(const InterruptGuard&) = delete;

private:
    void (*previousInt_)(int);
    void (*previousTerm_)(int);
};

/// The signal that arrived while a guard lived (since the last guard began), 0 for none.
int interruptSignal();

} // namespace volclip::app
