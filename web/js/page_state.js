// What the page knows at a given moment, shared by its modules (js/app.js,
// js/form.js, js/live.js): the presets, the form's document, the selected
// session and its stream.
export const state = {
  schema: null,         // GET /api/schema: the engine's defaults and allowed names
  presets: [],          // summaries from GET /api/presets
  preset: null,         // the chosen preset's full document
  edited: null,         // the form's current document
  sessions: [],
  current: null,        // {id, model, config, preset, derived}
  stream: null,         // EventSource of the current session
  changes: new Set(),   // live changes already marked
  live: {},             // live values after the last change, flat keys
  nextIndex: 0,         // index of the next sample expected
  every: 1,             // stride of the chart's samples
  selection: 0,         // bumped by each selectSession(); older loads stop
  presetChosen: false,  // the user picked a preset in the form since the last table click
  info: null,           // last GET /api/sessions/{id}
};
