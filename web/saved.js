// The saved missions (serve --state-dir, docs/saved-state.md): while no mission is running and
// the server holds an unfinished one, the "Continue the saved mission" button continues the
// newest (POST /api/mission/continue), its title saying which and how far it had come. The
// form's "Map" list offers every saved mission's map to start a new mission on
// (`known_map` of POST /api/mission/start).

const REFRESH_MS = 5000;

/**
 * Shows `button` for the newest unfinished saved mission and fills `maps` (a select whose
 * first option, value "", is a new building) with the saved missions. `headers` authorises
 * the request, `active()` says whether a mission is running (then the button stays hidden)
 * and `go(name)` continues one.
 */
export function showSaved(button, maps, headers, active, go) {
  let newest = null;
  let all = [];
  function show() {
    button.hidden = newest === null || active();
    if (newest) {
      const cov = Number.isFinite(newest.camera_coverage_of_known)
        ? `, camera ${Math.round(newest.camera_coverage_of_known * 100)} % of the known floor`
        : "";
      button.textContent = `Continue the saved mission (${newest.world}, ${Math.round(newest.saved_at_s)} s)`;
      button.title = `Continue ${newest.name} (${newest.world}) from ${Math.round(newest.saved_at_s)} s${cov}, saved when ${newest.reason}`;
    }
  }
  async function refresh() {
    try {
      const res = await fetch("/api/saved", { headers, cache: "no-store" });
      if (!res.ok) throw new Error(`${res.status}`);
      const body = await res.json();
      all = Array.isArray(body.saved) ? body.saved : [];
      newest = all.find((s) => !s.finished) || null;
    } catch {
      newest = null;
      all = [];
    }
    fillMaps();
    show();
  }
  function fillMaps() {
    const chosen = maps.value;
    const names = all.map((s) => String(s.name));
    const shown = [...maps.options].slice(1).map((o) => o.value);
    if (names.join("\n") !== shown.join("\n")) {
      while (maps.options.length > 1) maps.remove(1);
      for (const s of all) {
        const o = document.createElement("option");
        o.value = String(s.name);
        o.dataset.world = String(s.world);
        o.textContent = `${s.world}, saved at ${Math.round(s.saved_at_s)} s (${s.name})`;
        maps.append(o);
      }
      maps.value = names.includes(chosen) ? chosen : "";
    }
    maps.closest("label").hidden = all.length === 0;
  }
  button.addEventListener("click", async () => {
    if (!newest) return;
    const name = newest.name;
    button.hidden = true;
    await go(name);
    refresh();
  });
  refresh();
  setInterval(refresh, REFRESH_MS);
  return { refresh: show };
}
