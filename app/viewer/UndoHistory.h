#pragma once

#include <cstddef>
#include <optional>
#include <utility>
#include <vector>

namespace volclip::app {

/// Undo and redo over states of one kind (the viewer's UndoState): a step is the state as it
/// stood at one commit(). `State` needs operator==.
template <class State>
class UndoHistory {
public:
    enum class Direction { Undo, Redo };

    /// At most `depth` steps back; older ones are forgotten.
    explicit UndoHistory(std::size_t depth) : depth_(depth) {}

    /// Record the state committed last as a step when `now` differs from it, and commit `now`;
    /// a new step drops what could have been redone. Nothing while a step is being restored.
    void commit(State now)
    {
        if (restoring_) return;
        if (!committed_) {
            committed_ = std::move(now);
            return;
        }
        if (now == *committed_) return;
        undo_.push_back(std::move(*committed_));
        if (undo_.size() > depth_) undo_.erase(undo_.begin());
        redo_.clear();
        committed_ = std::move(now);
    }

    /// Forget every step: `now` is the first.
    void clear(State now)
    {
        if (restoring_) return;
        undo_.clear();
        redo_.clear();
        committed_ = std::move(now);
    }

    /// After a failed build's rollback put the state back: the step it was asked in is `now`,
    /// not one to undo to.
    void rolledBack(State now)
    {
        if (restoring_ || !committed_) return;
        if (!undo_.empty() && undo_.back() == now) undo_.pop_back();
        committed_ = std::move(now);
    }

    /// Undo or redo: commits `now`, moves it onto the other stack and commits the step on top of
    /// this direction's, which it returns for the caller to restore. Nullopt when there is none,
    /// or while a step is being restored.
    std::optional<State> move(Direction direction, State now)
    {
        if (restoring_) return std::nullopt;
        commit(std::move(now));
        std::vector<State>& from = direction == Direction::Undo ? undo_ : redo_;
        std::vector<State>& to = direction == Direction::Undo ? redo_ : undo_;
        if (from.empty()) return std::nullopt;
        to.push_back(*committed_);
        committed_ = std::move(from.back());
        from.pop_back();
        return committed_;
    }

    /// The step move() returned is being restored by a build: nothing is committed or moved
    /// until restored() or restoreFailed().
    void beginRestoring(Direction direction) { restoring_ = direction; }
    /// The build applied: `now` is the state committed.
    void restored(State now)
    {
        restoring_.reset();
        committed_ = std::move(now);
    }
    /// The build failed: the step goes back onto the stack it came from, the state left comes
    /// off the other, and `now` (the state still shown) is committed.
    void restoreFailed(State now)
    {
        if (!restoring_ || !committed_) return;
        const Direction from = *std::exchange(restoring_, std::nullopt);
        std::vector<State>& back = from == Direction::Undo ? undo_ : redo_;
        std::vector<State>& forth = from == Direction::Undo ? redo_ : undo_;
        back.push_back(*committed_);
        if (!forth.empty()) forth.pop_back();
        committed_ = std::move(now);
    }

    bool restoring() const { return restoring_.has_value(); }
    std::size_t undoSteps() const { return undo_.size(); }
    std::size_t redoSteps() const { return redo_.size(); }

private:
    std::size_t depth_;
    std::vector<State> undo_;
    std::vector<State> redo_;
    std::optional<State> committed_; ///< the state at the last commit()
    std::optional<Direction> restoring_;
};

} // namespace volclip::app
