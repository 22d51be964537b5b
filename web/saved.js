// The saved missions (serve --state-dir, docs/saved-state.md): while no mission is running and
// the server holds an unfinished one, the "Continue the saved mission" button continues the
// newest (POST /api/mission/continue), its title saying which and how far it had come.

const REFRESH_MS = 5000;

/**
 * Shows `button` for the newest unfinished saved mission. `headers` authorises the request,
 * `active()` says whether a mission is running (then the button stays hidden) and
 * `go(name)` continues one.
 */
export function showSaved(button, headers, active, go) {
  let newest = null;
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
      newest = (body.saved || []).find((s) => !s.finished) || null;
    } catch {
      newest = null;
    }
    show();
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
