// Placeholder client: shows the latest sample of the state stream.
(function () {
  const $ = (id) => document.getElementById(id);
  let batches = 0;
  function connect() {
    const ws = new WebSocket(`ws://${location.host}/ws`);
    ws.onopen = () => { $("conn").textContent = "open"; };
    ws.onclose = () => { $("conn").textContent = "closed, retrying"; setTimeout(connect, 1000); };
    ws.onmessage = (ev) => {
      const m = JSON.parse(ev.data);
      if (m.type === "hello") $("ctrl").textContent = m.controller;
      if (m.type === "event" && m.event === "controller") $("ctrl").textContent = m.controller;
      if (m.type !== "state" || m.t.length === 0) return;
      const i = m.t.length - 1, f = (x) => x.toFixed(2);
      $("t").textContent = m.t[i].toFixed(3);
      $("att").textContent = `${f(m.phi[i])}, ${f(m.theta[i])}, ${f(m.psi[i])}`;
      $("sp").textContent = `${f(m.phi_d[i])}, ${f(m.theta_d[i])}, ${f(m.psi_d[i])}`;
      $("err").textContent = f(m.err_deg[i]);
      $("n").textContent = String(++batches);
    };
  }
  connect();
})();
