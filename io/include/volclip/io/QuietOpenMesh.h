#pragma once

namespace volclip::io {

/// While alive, OpenMesh's log and error streams are off: code that turns OpenMesh's problems
/// into volclip::Error would otherwise repeat them on stderr. Restores the previous state.
class QuietOpenMesh {
public:
    QuietOpenMesh();
    ~QuietOpenMesh();
    QuietOpenMesh(const QuietOpenMesh&) = delete;
    QuietOpenMesh& operator=(const QuietOpenMesh&) = delete;

private:
    bool errorsWereOn_;
    bool logWasOn_;
};

} // namespace volclip::io
