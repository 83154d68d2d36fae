// One undo history for every edit the page makes: paint strokes, mount toggles and light edits (added,
// moved, re-powered, deleted, or replaced by a locate). An entry is { kind, undo(), redo() }; Ctrl+Z and
// Ctrl+Y (Ctrl+Shift+Z) walk it, whatever has the focus.
export class History {
  constructor(changed) { this.done = []; this.undone = []; this.changed = changed; }
  push(entry) { this.done.push(entry); this.undone = []; this.changed(); }
  undo() { return this._step(this.done, this.undone, "undo"); }
  redo() { return this._step(this.undone, this.done, "redo"); }
  clear() { this.done = []; this.undone = []; this.changed(); }
  kinds() { return { undo: this.done.map((e) => e.kind), redo: this.undone.map((e) => e.kind) }; }
  _step(from, to, how) {
    const entry = from.pop();
    if (!entry) return false;
    entry[how]();
    to.push(entry);
    this.changed();
    return true;
  }
}

// An edit of a value the page holds whole (the lights, the mount): its state before and after, copied.
export function snapshotEdit(kind, before, after, restore) {
  return { kind, undo: () => restore(structuredClone(before)), redo: () => restore(structuredClone(after)) };
}
