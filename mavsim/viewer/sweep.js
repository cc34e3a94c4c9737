// mavsim sweep viewer: a picker of (cell, replication) and the cell's summary row.
"use strict";
(function () {
  const S = JSON.parse(document.getElementById("sweep-data").textContent);
  const box = document.getElementById("sweep");
  const pick = document.getElementById("pick");
  const current = new URLSearchParams(location.hash.slice(1)).get("flight") || "0";
  S.picks.forEach((p, i) => {
    const o = document.createElement("option");
    o.value = String(i);
    o.textContent = "cell " + p.cell + ", replication " + p.replication;
    pick.appendChild(o);
  });
  pick.value = current;
  // switching flights reloads the page on the new address (no network: same file)
  pick.addEventListener("change", () => {
    location.hash = "flight=" + pick.value;
    location.reload();
  });
  const cell = (S.picks[parseInt(current, 10)] || S.picks[0]).cell;
  const row = S.rows.find((r) => r.cell === cell) || {};
  const table = document.getElementById("sweep-row");
  for (const [k, v] of Object.entries(row)) {
    const tr = document.createElement("tr");
    const a = document.createElement("td"); a.textContent = k;
    const b = document.createElement("td");
    b.textContent = typeof v === "number" && !Number.isInteger(v) ? v.toPrecision(4) : String(v);
    tr.append(a, b); table.appendChild(tr);
  }
  const note = document.createElement("p");
  note.textContent = "folder " + S.folder + ", cell " + cell + "; the summary row is the " +
    "cell's; the flight is replayed on the discrete-event engine" +
    (S.engine === "des" ? "" : " (the folder's engine: " + S.engine + "; the fast engine " +
      "has the same distributions, other draws per replication)") + ".";
  box.insertBefore(note, table);
  box.hidden = false;
})();
