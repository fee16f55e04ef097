#pragma once
// An undoable edit of the examiner made of two functions (redo, undo), for its QUndoStack.

#include <QUndoCommand>
#include <functional>

namespace thead::app {

class FnCommand : public QUndoCommand {
 public:
  FnCommand(const QString& text, std::function<void()> redo, std::function<void()> undo)
      : QUndoCommand(text), redo_(std::move(redo)), undo_(std::move(undo)) {}
  void redo() override { redo_(); }
  void undo() override { undo_(); }

 private:
  std::function<void()> redo_, undo_;
};

}  // namespace thead::app
