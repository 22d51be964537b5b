// The live stream (docs/websocket.md): one WebSocket, reconnected with backoff, text frames
// parsed as JSON messages and binary frames decoded as map tiles. Nothing here touches the
// page; the owner gets callbacks.

const BACKOFF_MIN_S = 0.5;
const BACKOFF_MAX_S = 5;
// After this many failed attempts in a row the state reads "offline" (it keeps retrying).
const OFFLINE_AFTER = 5;
// Keepalive: the server answers {"type": "ping"} with a pong; silence this long means the
// connection is dead even if the socket has not noticed (laptop asleep, cable pulled).
const PING_EVERY_MS = 10000;
const SILENCE_MS = 30000;

/** Decodes a binary tile frame: 12-byte little-endian header, then width x height cells. */
export function decodeTile(buf) {
  if (!(buf instanceof ArrayBuffer) || buf.byteLength < 12) {
    throw new Error(`tile frame of ${buf && buf.byteLength} bytes, shorter than its header`);
  }
  const dv = new DataView(buf);
  const tile = {
    layer: dv.getUint8(0),
    tx: dv.getUint16(2, true),
    ty: dv.getUint16(4, true),
    width: dv.getUint16(6, true),
    height: dv.getUint16(8, true),
  };
  const n = tile.width * tile.height;
  if (buf.byteLength - 12 < n) {
    throw new Error(`tile ${tile.tx},${tile.ty}: ${buf.byteLength - 12} bytes for ${n} cells`);
  }
  tile.cells = new Uint8Array(buf, 12, n);
  return tile;
}

export class Stream {
  /**
   * @param {string} url ws:// or wss:// URL
   * @param {{onState: (state: string, detail: object) => void,
   *          onMessage: (msg: object) => void,
   *          onTile: (tile: object) => void}} handlers
   */
  constructor(url, handlers) {
    this.url = url;
    this.handlers = handlers;
    this.ws = null;
    this.failures = 0;
    this.retryTimer = null;
    this.countdownTimer = null;
    this.pingTimer = null;
    this.lastHeard = 0;
    this.state = "connecting";
  }

  start() {
    this.connect();
  }

  setState(state, detail = {}) {
    this.state = state;
    try {
      this.handlers.onState(state, detail);
    } catch (e) {
      console.error("connection state handler failed", e);
    }
  }

  connect() {
    this.clearTimers();
    this.setState(this.failures >= OFFLINE_AFTER ? "offline" : "connecting", { retryIn: 0 });
    let ws;
    try {
      ws = new WebSocket(this.url);
    } catch (e) {
      console.error("cannot open the WebSocket", e);
      this.scheduleRetry();
      return;
    }
    ws.binaryType = "arraybuffer";
    this.ws = ws;
    let greeted = false;

    ws.onopen = () => {
      this.lastHeard = Date.now();
      this.pingTimer = setInterval(() => this.keepalive(), PING_EVERY_MS);
    };
    ws.onmessage = (ev) => {
      if (ws !== this.ws) return;
      this.lastHeard = Date.now();
      if (typeof ev.data === "string") {
        let msg;
        try {
          msg = JSON.parse(ev.data);
        } catch (e) {
          console.warn("malformed message skipped:", e.message, ev.data.slice(0, 200));
          return;
        }
        if (msg === null || typeof msg !== "object" || typeof msg.type !== "string") {
          console.warn("message without a type skipped:", ev.data.slice(0, 200));
          return;
        }
        if (msg.type === "hello" && !greeted) {
          greeted = true;
          // A good connection: the next failure starts the backoff from the bottom again.
          this.failures = 0;
          if (msg.protocol !== 1) {
            console.warn(`server speaks protocol ${msg.protocol}; this page knows 1`);
          }
          this.setState("live", { server: msg.server });
        }
        if (msg.type === "pong") return;
        this.dispatch("onMessage", msg);
      } else if (ev.data instanceof ArrayBuffer) {
        let tile;
        try {
          tile = decodeTile(ev.data);
        } catch (e) {
          console.warn("malformed tile skipped:", e.message);
          return;
        }
        this.dispatch("onTile", tile);
      }
    };
    ws.onerror = () => {
      // onclose follows and does the work; the browser already logs the reason.
    };
    ws.onclose = () => {
      if (ws !== this.ws) return;
      this.ws = null;
      this.failures += 1;
      this.scheduleRetry();
    };
  }

  dispatch(which, arg) {
    try {
      this.handlers[which](arg);
    } catch (e) {
      // One bad message must not take the stream down: log it and go on with the next.
      console.error(`handling ${arg && arg.type ? arg.type : "tile"} failed`, e, arg);
    }
  }

  keepalive() {
    const ws = this.ws;
    if (!ws || ws.readyState !== WebSocket.OPEN) return;
    if (Date.now() - this.lastHeard > SILENCE_MS) {
      console.warn("no word from the server for 30 s; reconnecting");
      ws.close();
      // Some browsers delay onclose on a dead link: do not wait for it.
      this.ws = null;
      this.failures += 1;
      this.scheduleRetry();
      return;
    }
    try {
      ws.send('{"type":"ping"}');
    } catch (e) {
      console.warn("ping failed", e);
    }
  }

  scheduleRetry() {
    this.clearTimers();
    const delay = Math.min(BACKOFF_MAX_S, BACKOFF_MIN_S * 2 ** Math.max(0, this.failures - 1));
    const due = Date.now() + delay * 1000;
    const state = this.failures >= OFFLINE_AFTER ? "offline" : "reconnecting";
    const tick = () => this.setState(state, { retryIn: Math.max(0, (due - Date.now()) / 1000) });
    tick();
    this.countdownTimer = setInterval(tick, 250);
    this.retryTimer = setTimeout(() => this.connect(), delay * 1000);
  }

  clearTimers() {
    clearTimeout(this.retryTimer);
    clearInterval(this.countdownTimer);
    clearInterval(this.pingTimer);
    this.retryTimer = this.countdownTimer = this.pingTimer = null;
  }
}
