// The recorded missions (serve --record): GET /api/recordings as a list of download links,
// refreshed every few seconds. A link carries the page's token in the query (docs/security.md).

const REFRESH_MS = 10000;

function size(bytes) {
  return bytes >= 1048576 ? `${(bytes / 1048576).toFixed(1)} MB` : `${Math.max(1, Math.round(bytes / 1024))} kB`;
}

/** Fills `list` (a <ul>) from the API; `headers` authorises the request. */
export function showRecordings(list, note, token, headers) {
  async function refresh() {
    try {
      const res = await fetch("/api/recordings", { headers, cache: "no-store" });
      if (!res.ok) throw new Error(`${res.status}`);
      const body = await res.json();
      note.textContent = body.recording ? "" : "not recorded (--no-record)";
      list.replaceChildren(
        ...body.recordings.map((r) => {
          const li = document.createElement("li");
          const a = document.createElement("a");
          a.className = "link";
          a.href = `/api/recordings/${encodeURIComponent(r.name)}${token ? `?token=${encodeURIComponent(token)}` : ""}`;
          a.download = r.name;
          a.textContent = r.name;
          const meta = document.createElement("span");
          meta.className = "muted small";
          const d = r.duration_s == null ? (r.complete ? "" : ", open") : `, ${Math.round(r.duration_s)} s`;
          meta.textContent = ` ${size(r.size_bytes)}${d}`;
          li.append(a, meta);
          return li;
        }),
      );
    } catch {
      note.textContent = "recordings unavailable";
    }
  }
  refresh();
  setInterval(refresh, REFRESH_MS);
}
