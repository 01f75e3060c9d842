# Sourced by the scripts: the Debian 12 packages volclip needs, and install_missing, which
# installs those of the packages it is given that are not installed yet.

volclip_packages=(
    cmake ninja-build g++ pkg-config zlib1g-dev
    libvtk9-dev libopenmesh-dev libglfw3-dev libglm-dev libopencv-dev libimgui-dev
    libepoxy-dev libegl-dev libgl-dev libegl1 libegl-mesa0 libgl1-mesa-dri
    nlohmann-json3-dev libcli11-dev libgtest-dev libbenchmark-dev
    xvfb xauth libxtst-dev mricron-data
    libgdcm-dev libopenjp2-7-dev python3-pydicom dicom3tools libgiftiio-dev
    python3-dev pybind11-dev python3-numpy python3-pytest python3-nibabel python3-matplotlib
    python3-dask python3-distributed chromium
)

install_missing() {
    local missing=() package sudo=""
    for package in "$@"; do
        dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" ||
            missing+=("$package")
    done
    ((${#missing[@]})) || return 0
    echo "$(basename "$0" .sh): installing ${missing[*]}"
    if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
    $sudo apt-get update -q
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
}
