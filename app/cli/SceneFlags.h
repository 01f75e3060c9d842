#pragma once

#include "volclip/scene/Scene.h"
#include "volclip/scene/SceneSpec.h"

#include <CLI/CLI.hpp>

#include <cstddef>
#include <string>
#include <vector>

namespace volclip::app {

using scene::Scene;

/// Checks of a number flag whose refusals read as a person writes them: "must be positive (got
/// -1)" (CLI11's own validators print the largest double as their bound).
CLI::Validator positiveNumber();
CLI::Validator nonNegativeNumber();

/// The scene flags that `render`, `view`, `export tags` and `bench` share (docs/cli.md), mapped
/// onto a SceneSpec. `--preset` comes first: CLI11 runs option callbacks in the order the options
/// were added, so the preset is laid over the defaults and the flags given then override it.
struct SceneFlags {
    scene::SceneSpec spec;
    std::string presetPath;          ///< the --preset file laid under the flags, if any
    std::size_t presetTagStyles = 0; ///< the preset's tag styles, before the flags' ones
    /// The command the flags were added to (addSceneFlags): which of them were given.
    const CLI::App* command = nullptr;

    // Flags that combine after parsing (finish()).
    std::string clipLabels; ///< --clip-labels IDS
    std::vector<std::string> clipMeshes;
    std::vector<std::string> clipShapes;
    std::vector<std::string> clipOperations; ///< --clip-op, one per object after the first
    std::vector<std::string> tagTfs;         ///< --tag-tf IDS=NAME
    std::vector<std::string> tagColours;     ///< --tag-colour IDS=COLOUR
    bool tagLabelsGiven = false;
    bool tagUnclippedGiven = false;
    /// --overlay FILE (repeatable), and each overlay option as given: once (for every overlay)
    /// or once for each overlay, in order.
    std::vector<std::string> overlayFiles;
    std::vector<std::string> overlayColours;
    std::vector<std::string> overlayNegativeColours;
    std::vector<std::string> overlayThresholds; ///< LO or LO,HI
    std::vector<std::string> overlayOpacities;
    std::vector<std::string> overlayFrames;
    std::vector<std::string> overlayStyles;
    bool overlayUnclipped = false; ///< for every overlay

    /// Which flag combinations finish() refuses: all of them, or (for bench, whose tag rows
    /// take the tag flags with or without --tags and --labels) all but those of the tags.
    enum class Checks { All, AllButTags };

    /// The spec the flags ask for, the preset's under them. Throws Error naming the flag for
    /// flags that do not fit (--clip-op with a preset's objects, --tag-labels without --tags on,
    /// an overlay option without an overlay or given neither once nor once per overlay, ...).
    scene::SceneSpec finish(Checks checks = Checks::All) const;

    /// Whether any of `flags` ("--clip-labels" or "--clip-labels/--clip-mesh") was given.
    bool gave(const std::string& flags) const;
};

void addSceneFlags(CLI::App& command, SceneFlags& flags);

/// Build the scene of `spec` (finish()'s of `flags`), printing its warnings; an error about a
/// part of the spec names what gave it (flagError). Through `builder` when given (the viewer
/// builds on with it).
Scene buildScene(const scene::SceneSpec& spec, const SceneFlags* flags = nullptr,
                 scene::SceneBuilder* builder = nullptr);

/// The flag that sets the spec field of a SpecError ("tags.unclipped" -> "--tag-unclipped"), or
/// the field itself when no flag does.
std::string flagForField(const std::string& field);

/// The error a front end of flags gives for a SpecError: the field's flag when the flag was
/// given (or there is no preset), else the preset's file and key ("P.json: tags.labels: ...").
Error flagError(const scene::SpecError& e, const SceneFlags* flags);

} // namespace volclip::app
