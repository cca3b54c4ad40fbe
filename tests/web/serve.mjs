// `tempomesh serve` on a free loopback port for the browser tests and benches:
// started here, its port read from the first line it writes, stopped by the
// caller (server.kill()).
//   const { server, base } = await startServe(cli, ['DIR', '--player', 'web']);
import { spawn } from 'node:child_process';

export async function startServe(cli, args, timeoutMs = 10000) {
  const server = spawn(cli, ['serve', ...args, '--port', '0', '-q'], { stdio: ['ignore', 'ignore', 'pipe'] });
  const port = await new Promise((resolve, reject) => {
    let text = '';
    const timer = setTimeout(() => {
      server.kill('SIGTERM');
      reject(new Error(`serve did not start: ${text}`));
    }, timeoutMs);
    server.on('exit', (code) => { clearTimeout(timer); reject(new Error(`serve exited (${code}): ${text}`)); });
    server.stderr.on('data', (d) => {
      text += d;
      const m = /http:\/\/127\.0\.0\.1:(\d+)\//.exec(text);
      if (m) { clearTimeout(timer); resolve(Number(m[1])); }
    });
  });
  return { server, port, base: `http://127.0.0.1:${port}/` };
}

/** Debian's Chromium as the tests launch it: headless, WebGL by SwiftShader. */
export const chromiumPath = process.env.TEMPOMESH_CHROMIUM || '/usr/bin/chromium';
export const chromiumArgs = ['--enable-unsafe-swiftshader', '--use-angle=swiftshader', '--no-sandbox'];
