// The dashboard's build: one HTML entry, hashed JS and CSS files (no inline scripts or styles,
// so the server's CSP, script-src 'self' and style-src 'self', holds), output in web/dist,
// which the server serves. `npm run dev` proxies the API to a server on AUVTUNE_URL.
import { defineConfig } from "vitest/config";

const backend = process.env.AUVTUNE_URL ?? "http://127.0.0.1:8080";

export default defineConfig({
  base: "/",
  build: {
    outDir: "dist",
    emptyOutDir: true,
    target: "es2022",
    sourcemap: false,
    // three.js is ~540 kB, in the 3D view's worker (and its on-page fallback, loaded only if needed).
    chunkSizeWarningLimit: 1000,
    assetsInlineLimit: 0,
  },
  server: {
    // The vehicle mesh comes from ../assets (the same file the snapshots' renderer reads).
    fs: { allow: [".", "../assets", "../config"] },
    proxy: {
      "/api": { target: backend, changeOrigin: false },
      "/ws": { target: backend.replace(/^http/, "ws"), ws: true },
    },
  },
  test: {
    include: ["test/**/*.test.ts"],
    environment: "node",
  },
});
