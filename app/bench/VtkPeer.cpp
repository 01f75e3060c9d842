#include "VtkPeer.h"

#include "volclip/core/Error.h"

#include <vtkAutoInit.h>
#include <vtkCamera.h>
#include <vtkColorTransferFunction.h>
#include <vtkGPUVolumeRayCastMapper.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkOpenGLRenderWindow.h>
#include <vtkOutputWindow.h>
#include <vtkPiecewiseFunction.h>
#include <vtkPlane.h>
#include <vtkPointData.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkUnsignedCharArray.h>
#include <vtkUnsignedShortArray.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstddef>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <type_traits>
#include <sstream>

// The object factories that make vtkRenderWindow/vtkGPUVolumeRayCastMapper::New() return the
// OpenGL implementations. Registration is reference counted, so this is harmless next to
// vtk_module_autoinit() in CMake, and it keeps the peer working without it.
VTK_MODULE_INIT(vtkRenderingOpenGL2);
VTK_MODULE_INIT(vtkRenderingVolumeOpenGL2);

namespace volclip::app {

namespace {

// ---------------------------------------------------------------------------------------------
// X display

/// Owns the Xvfb we started; terminated when the process exits normally. PR_SET_PDEATHSIG
/// covers the abnormal exits.
class XvfbServer {
public:
    XvfbServer() = default;
    XvfbServer(const XvfbServer&) = delete;
    XvfbServer& operator=(const XvfbServer&) = delete;
    ~XvfbServer() { stop(); }

    void adopt(pid_t pid) { pid_ = pid; }
    void stop() noexcept
    {
        if (pid_ <= 0) return;
        ::kill(pid_, SIGTERM);
        int status = 0;
        ::waitpid(pid_, &status, 0);
        pid_ = -1;
    }

private:
    pid_t pid_ = -1;
};

XvfbServer& xvfbServer()
{
    static XvfbServer server;
    return server;
}

bool canConnect(const sockaddr_un& address, socklen_t length)
{
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0) return false;
    const bool ok = ::connect(fd, reinterpret_cast<const sockaddr*>(&address), length) == 0;
    ::close(fd);
    return ok;
}

/// Whether DISPLAY is usable as far as we can tell without Xlib. Remote and unusual forms
/// ("host:10.0", "/path/to/socket") are trusted; a local ":N" must have a listening socket,
/// because VTK aborts the process on a bad X connection instead of reporting it.
bool displayLooksUsable(const char* display)
{
    if (display == nullptr || *display == '\0') return false;
    if (display[0] != ':') return true;
    char* end = nullptr;
    const long number = std::strtol(display + 1, &end, 10);
    if (end == display + 1 || (*end != '\0' && *end != '.')) return true;

    const std::string path = "/tmp/.X11-unix/X" + std::to_string(number);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::strncpy(address.sun_path, path.c_str(), sizeof(address.sun_path) - 1);
    if (canConnect(address, sizeof(address))) return true;

    // Linux abstract namespace: Xorg and Xvfb listen there too, and containers often lack
    // the /tmp/.X11-unix directory.
    sockaddr_un abstract{};
    abstract.sun_family = AF_UNIX;
    std::memcpy(abstract.sun_path + 1, path.data(), path.size());
    return canConnect(abstract, socklen_t(offsetof(sockaddr_un, sun_path) + 1 + path.size()));
}

bool onPath(const std::string& program)
{
    const char* path = std::getenv("PATH");
    if (path == nullptr) return false;
    std::stringstream dirs(path);
    std::string dir;
    while (std::getline(dirs, dir, ':')) {
        if (dir.empty()) continue;
        const std::filesystem::path candidate = std::filesystem::path(dir) / program;
        if (::access(candidate.c_str(), X_OK) == 0) return true;
    }
    return false;
}

const char* const kInstallXvfb =
    "VTK needs an X display to render and none is available: set DISPLAY or install Xvfb "
    "(Debian: apt-get install xvfb)";

/// Starts Xvfb with -displayfd and returns the display number it chose.
int startXvfb()
{
    if (!onPath("Xvfb")) throw Error(kInstallXvfb);

    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) throw Error("cannot start Xvfb: pipe() failed");
    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid < 0) {
        ::close(fds[0]);
        ::close(fds[1]);
        throw Error("cannot start Xvfb: fork() failed");
    }
    if (pid == 0) {
        // Child: only async-signal-safe calls until exec.
        ::prctl(PR_SET_PDEATHSIG, SIGTERM);
        if (::getppid() != parent) ::_exit(1);
        // The write end must survive exec (it was opened close-on-exec); dup2 clears the flag.
        int displayFd = 3;
        if (fds[1] == displayFd) {
            ::fcntl(displayFd, F_SETFD, 0);
        } else {
            ::dup2(fds[1], displayFd);
        }
        const int devNull = ::open("/dev/null", O_RDWR);
        if (devNull >= 0) {
            ::dup2(devNull, 0);
            ::dup2(devNull, 1);
            ::dup2(devNull, 2);
        }
        // Leave the parent's process group so a Ctrl-C aimed at the benchmark reaches Xvfb
        // only through PDEATHSIG, after the benchmark is gone.
        ::setpgid(0, 0);
        char* const argv[] = {const_cast<char*>("Xvfb"),     const_cast<char*>("-displayfd"),
                              const_cast<char*>("3"),        const_cast<char*>("-nolisten"),
                              const_cast<char*>("tcp"),      const_cast<char*>("-screen"),
                              const_cast<char*>("0"),        const_cast<char*>("2048x2048x24"),
                              const_cast<char*>("-noreset"), nullptr};
        ::execvp("Xvfb", argv);
        ::_exit(127);
    }
    ::close(fds[1]);

    // Xvfb writes "N\n" once it accepts connections; EOF means it died first.
    std::string text;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (text.find('\n') == std::string::npos) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) break;
        pollfd p{fds[0], POLLIN, 0};
        const int ready = ::poll(&p, 1, int(left.count()));
        if (ready < 0 && errno == EINTR) continue;
        if (ready <= 0) break;
        char buffer[32];
        const ssize_t n = ::read(fds[0], buffer, sizeof(buffer));
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) break;
        text.append(buffer, std::size_t(n));
    }
    ::close(fds[0]);

    char* end = nullptr;
    const long number = std::strtol(text.c_str(), &end, 10);
    if (text.find('\n') == std::string::npos || end == text.c_str() || number < 0) {
        ::kill(pid, SIGTERM);
        ::waitpid(pid, nullptr, 0);
        throw Error(std::string("Xvfb did not start (run `Xvfb -displayfd 1` to see why); ") +
                    kInstallXvfb);
    }
    xvfbServer().adopt(pid);
    return int(number);
}

// ---------------------------------------------------------------------------------------------
// VTK messages

/// Drops VTK's routine chatter and keeps its errors, so that they become a volclip::Error.
class CollectingOutputWindow : public vtkOutputWindow {
public:
    static CollectingOutputWindow* New();
    void DisplayText(const char*) override {}
    void DisplayWarningText(const char*) override {}
    void DisplayGenericWarningText(const char*) override {}
    void DisplayDebugText(const char*) override {}
    void DisplayErrorText(const char* text) override
    {
        if (text != nullptr && errors_.size() < 4000) errors_ += text;
    }

    const std::string& errors() const { return errors_; }
    void clear() { errors_.clear(); }

private:
    std::string errors_;
};
vtkStandardNewMacro(CollectingOutputWindow);

/// Installs a CollectingOutputWindow for its lifetime.
class ScopedOutputWindow {
public:
    ScopedOutputWindow() : previous_(vtkOutputWindow::GetInstance())
    {
        vtkOutputWindow::SetInstance(window_);
    }
    ScopedOutputWindow(const ScopedOutputWindow&) = delete;
    ScopedOutputWindow& operator=(const ScopedOutputWindow&) = delete;
    ~ScopedOutputWindow() { vtkOutputWindow::SetInstance(previous_); }

    /// Throws the errors VTK reported since the last call, prefixed with `what`.
    void throwIfErrors(const std::string& what)
    {
        if (window_->errors().empty()) return;
        std::string message = window_->errors();
        window_->clear();
        std::replace(message.begin(), message.end(), '\n', ' ');
        throw Error("VTK peer: " + what + ": " + message);
    }

private:
    vtkSmartPointer<vtkOutputWindow> previous_;
    vtkNew<CollectingOutputWindow> window_;
};

// ---------------------------------------------------------------------------------------------
// Scene

/// Voxels on `grid` as VTK image data with the same voxel-centre geometry, in an array of
/// `Array` (vtkUnsignedShortArray, vtkUnsignedCharArray) converted from `values`. `share`: VTK
/// reads `values` in place, which must then outlive the image (no copy of a big volume).
template <class Array, class T>
vtkSmartPointer<vtkImageData> imageOnGrid(const io::Grid& grid, const std::vector<T>& values,
                                          bool share)
{
    using Stored = typename Array::ValueType;
    if (grid.dims.x <= 0 || grid.dims.y <= 0 || grid.dims.z <= 0 ||
        values.size() != grid.voxelCount())
        throw Error("VTK peer: the voxel count does not match the grid");
    const glm::dvec3 spacing = grid.spacingMm();
    if (spacing.x <= 0.0 || spacing.y <= 0.0 || spacing.z <= 0.0)
        throw Error("VTK peer: the grid has a zero spacing");

    // VTK 9.1's GPU ray caster draws nothing for a mirroring direction matrix (its proxy box
    // turns inside out), so a left-handed grid is handed over with its i axis reversed: the
    // same voxels at the same world positions, with a rotation for a direction.
    glm::dmat4 worldFromVoxel = grid.worldFromVoxel;
    const bool mirrored = glm::determinant(glm::dmat3(worldFromVoxel)) < 0.0;
    if (mirrored) {
        worldFromVoxel[3] += double(grid.dims.x - 1) * worldFromVoxel[0];
        worldFromVoxel[0] = -worldFromVoxel[0];
    }

    auto image = vtkSmartPointer<vtkImageData>::New();
    image->SetDimensions(grid.dims.x, grid.dims.y, grid.dims.z);
    image->SetSpacing(spacing.x, spacing.y, spacing.z);
    const glm::dvec4 origin = worldFromVoxel[3];
    image->SetOrigin(origin.x, origin.y, origin.z);
    // Column lengths are the spacings; a sheared grid has no exact VTK equivalent and gets
    // its normalized (non-orthogonal) columns.
    double direction[9];
    for (int column = 0; column < 3; ++column) {
        const glm::dvec3 axis = glm::dvec3(worldFromVoxel[column]) / spacing[column];
        for (int row = 0; row < 3; ++row) direction[row * 3 + column] = axis[row];
    }
    image->SetDirectionMatrix(direction);

    vtkNew<Array> scalars;
    scalars->SetNumberOfComponents(1);
    if (share && !mirrored && std::is_same_v<Stored, T>) {
        // save = 1: VTK only reads the voxels and does not own them.
        scalars->SetArray(const_cast<Stored*>(reinterpret_cast<const Stored*>(values.data())),
                          vtkIdType(values.size()), /*save=*/1);
    } else {
        scalars->SetNumberOfTuples(vtkIdType(values.size()));
        Stored* target = scalars->GetPointer(0);
        const std::size_t rowLength = std::size_t(grid.dims.x);
        for (std::size_t row = 0; row < values.size() / rowLength; ++row) {
            const T* source = values.data() + row * rowLength;
            Stored* out = target + row * rowLength;
            for (std::size_t i = 0; i < rowLength; ++i)
                out[mirrored ? rowLength - 1 - i : i] = Stored(source[i]);
        }
    }
    image->GetPointData()->SetScalars(scalars);
    return image;
}

void addTransferFunction(const io::Volume& volume, const render::TransferFunction& tf,
                         vtkColorTransferFunction& colour, vtkPiecewiseFunction& opacity)
{
    if (tf.points.empty()) throw Error("VTK peer: the transfer function has no points");
    if (volume.scale == 0.0) throw Error("VTK peer: the volume's intensity scale is zero");
    colour.SetColorSpaceToRGB();
    colour.ClampingOn();
    opacity.ClampingOn();
    for (const render::TfPoint& point : tf.points) {
        // VTK samples the stored values, so the points move from scanner units to stored ones.
        const double stored = (point.value - volume.offset) / volume.scale;
        colour.AddRGBPoint(stored, point.colour.r, point.colour.g, point.colour.b);
        opacity.AddPoint(stored, std::clamp(point.opacity, 0.0, 1.0));
    }
}

void applyCamera(vtkCamera& vtk, const render::OrbitCamera& camera)
{
    const glm::dvec3 eye = camera.eyeWorld();
    const glm::dvec3 up = camera.upWorld();
    vtk.SetPosition(eye.x, eye.y, eye.z);
    vtk.SetFocalPoint(camera.target.x, camera.target.y, camera.target.z);
    vtk.SetViewUp(up.x, up.y, up.z);
    vtk.SetViewAngle(camera.effectiveViewAngleDeg());
}

std::string rendererFromCapabilities(const char* report)
{
    const std::string text = report != nullptr ? report : "";
    const std::string key = "OpenGL renderer string:";
    const std::size_t at = text.find(key);
    if (at == std::string::npos) return "unknown";
    std::size_t begin = at + key.size();
    const std::size_t end = text.find('\n', begin);
    std::string value = text.substr(begin, end == std::string::npos ? end : end - begin);
    const auto notSpace = [](unsigned char c) { return !std::isspace(c); };
    value.erase(value.begin(), std::find_if(value.begin(), value.end(), notSpace));
    value.erase(std::find_if(value.rbegin(), value.rend(), notSpace).base(), value.end());
    return value.empty() ? "unknown" : value;
}

} // namespace

void ensureXDisplay()
{
    static std::mutex mutex;
    const std::lock_guard lock(mutex);
    if (displayLooksUsable(std::getenv("DISPLAY"))) return;
    const int number = startXvfb();
    char display[32];
    std::snprintf(display, sizeof(display), ":%d", number);
    ::setenv("DISPLAY", display, 1);
}

PeerRun renderWithVtk(const io::Volume& volume, const render::TransferFunction& tf,
                      const render::OrbitCamera& camera, const render::RenderSettings& settings,
                      int frames, double azimuthStepDeg, const PeerClipping& clipping)
{
    if (frames < 1) throw Error("VTK peer: --frames must be at least 1");
    if (settings.size.x < 1 || settings.size.y < 1)
        throw Error("VTK peer: the frame size must be at least 1x1");
    ensureXDisplay();
    ScopedOutputWindow messages;

    const vtkSmartPointer<vtkImageData> image =
        imageOnGrid<vtkUnsignedShortArray>(volume.grid, volume.stored, /*share=*/true);
    const glm::dvec3 spacing = volume.grid.spacingMm();
    const double minSpacing = std::min({spacing.x, spacing.y, spacing.z});

    vtkNew<vtkGPUVolumeRayCastMapper> mapper;
    mapper->SetInputData(image);
    mapper->AutoAdjustSampleDistancesOff();
    mapper->LockSampleDistanceToInputSpacingOff();
    mapper->SetSampleDistance(float(settings.stepVoxels * minSpacing));
    mapper->SetImageSampleDistance(1.0f);
    mapper->UseJitteringOff();
    if (tf.mode == render::RenderMode::MaximumIntensity)
        mapper->SetBlendModeToMaximumIntensity();
    else
        mapper->SetBlendModeToComposite();

    vtkNew<vtkColorTransferFunction> colour;
    vtkNew<vtkPiecewiseFunction> opacity;
    addTransferFunction(volume, tf, *colour, *opacity);

    vtkNew<vtkVolumeProperty> property;
    property->SetColor(colour);
    property->SetScalarOpacity(opacity);
    property->SetInterpolationTypeToLinear();
    // Our opacities are per voxel length; VTK's are per ScalarOpacityUnitDistance.
    property->SetScalarOpacityUnitDistance(minSpacing);
    property->SetShade(settings.shading && tf.mode == render::RenderMode::Composite ? 1 : 0);
    property->SetAmbient(settings.lighting.ambient);
    property->SetDiffuse(settings.lighting.diffuse);
    property->SetSpecular(settings.lighting.specular);
    property->SetSpecularPower(settings.lighting.shininess);
    property->IndependentComponentsOn();

    if (clipping.planeOriginMm) {
        vtkNew<vtkPlane> plane;
        plane->SetOrigin(clipping.planeOriginMm->x, clipping.planeOriginMm->y,
                         clipping.planeOriginMm->z);
        plane->SetNormal(clipping.planeNormal.x, clipping.planeNormal.y, clipping.planeNormal.z);
        mapper->AddClippingPlane(plane);
    }
    // The label-map mask and its transfer functions stay alive until the frames are drawn.
    vtkSmartPointer<vtkImageData> mask;
    std::vector<vtkSmartPointer<vtkColorTransferFunction>> labelColours;
    std::vector<vtkSmartPointer<vtkPiecewiseFunction>> labelOpacities;
    if (clipping.labels) {
        if (clipping.labels->grid.dims != volume.grid.dims)
            throw Error("VTK peer: the label map is not on the volume's grid");
        if (clipping.labelTfs.size() > 255)
            throw Error("VTK peer: VTK's label-map masks hold at most 255 labels, not " +
                        std::to_string(clipping.labelTfs.size()));
        mask = imageOnGrid<vtkUnsignedCharArray>(clipping.labels->grid, clipping.labels->labels,
                                                 /*share=*/false);
        mapper->SetMaskInput(mask);
        mapper->SetMaskTypeToLabelMap();
        for (std::size_t i = 0; i < clipping.labelTfs.size(); ++i) {
            labelColours.push_back(vtkSmartPointer<vtkColorTransferFunction>::New());
            labelOpacities.push_back(vtkSmartPointer<vtkPiecewiseFunction>::New());
            addTransferFunction(volume, clipping.labelTfs[i], *labelColours.back(),
                                *labelOpacities.back());
            property->SetLabelColor(int(i + 1), labelColours.back());
            property->SetLabelScalarOpacity(int(i + 1), labelOpacities.back());
        }
    }

    vtkNew<vtkVolume> actor;
    actor->SetMapper(mapper);
    actor->SetProperty(property);

    vtkNew<vtkRenderer> renderer;
    renderer->SetBackground(settings.background.r, settings.background.g, settings.background.b);
    renderer->AddVolume(actor);
    // The renderer's automatic light is a headlight, like volclip's.

    vtkNew<vtkRenderWindow> window;
    window->SetOffScreenRendering(1);
    window->SetMultiSamples(0);
    window->SetSize(settings.size.x, settings.size.y);
    window->AddRenderer(renderer);
    if (!window->SupportsOpenGL()) {
        const char* display = std::getenv("DISPLAY");
        std::string why;
        if (auto* gl = vtkOpenGLRenderWindow::SafeDownCast(window))
            why = gl->GetOpenGLSupportMessage();
        std::replace(why.begin(), why.end(), '\n', ' ');
        throw Error("VTK peer: VTK cannot create an OpenGL 3.2 context on DISPLAY=" +
                    std::string(display != nullptr ? display : "") +
                    (why.empty() ? "" : ": " + why));
    }
    messages.throwIfErrors("creating the OpenGL context");

    render::OrbitCamera orbit = camera;
    const auto renderFrame = [&](int index) {
        orbit.azimuthDeg = camera.azimuthDeg + azimuthStepDeg * index;
        applyCamera(*renderer->GetActiveCamera(), orbit);
        renderer->ResetCameraClippingRange();
        window->Render();
        window->WaitForCompletion();
    };

    renderFrame(0); // warm-up: context, shader compilation, texture upload
    messages.throwIfErrors("rendering the first frame");
    PeerRun run;
    run.glRenderer = rendererFromCapabilities(window->ReportCapabilities());
    if (!mapper->IsRenderSupported(window, property))
        throw Error("VTK peer: vtkGPUVolumeRayCastMapper is not supported by " + run.glRenderer);

    run.frameSeconds.reserve(std::size_t(frames));
    for (int i = 0; i < frames; ++i) {
        const auto start = std::chrono::steady_clock::now();
        renderFrame(i);
        const auto stop = std::chrono::steady_clock::now();
        run.frameSeconds.push_back(std::chrono::duration<double>(stop - start).count());
    }
    messages.throwIfErrors("rendering");

    const int width = settings.size.x;
    const int height = settings.size.y;
    vtkNew<vtkUnsignedCharArray> pixels;
    // Offscreen, the finished frame is in the back buffer; VTK's rows run bottom to top.
    if (window->GetRGBACharPixelData(0, 0, width - 1, height - 1, /*front=*/0, pixels) == 0 ||
        pixels->GetNumberOfTuples() != vtkIdType(width) * height)
        throw Error("VTK peer: reading the last frame back failed");
    messages.throwIfErrors("reading the last frame back");
    run.lastFrame = io::Image(width, height);
    const unsigned char* source = pixels->GetPointer(0);
    for (int y = 0; y < height; ++y) {
        const unsigned char* row = source + std::size_t(height - 1 - y) * width * 4;
        std::uint8_t* target = run.lastFrame.pixel(0, y);
        std::memcpy(target, row, std::size_t(width) * 4);
        // Composited over the opaque background, like volclip's frames.
        for (int x = 0; x < width; ++x) target[x * 4 + 3] = 255;
    }
    return run;
}

} // namespace volclip::app
