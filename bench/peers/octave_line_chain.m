% Octave peer of benchmark (a): ode15s (SUNDIALS IDA underneath in Octave)
% with the analytic sparse constant Jacobian and per-state AbsTol (Kirchhoff's
% atol times each state's nominal magnitude), integrating [0, T_rise] and
% [T_rise, T_end] as two calls with the 1 ms output grid (see --sub). Only the calls are
% timed. Same equations and state order as bench/peers/line_chain.py.
%
%   octave-cli -q bench/peers/octave_line_chain.m --n 10 --rtol 1e-6 --atol 1e-9 --out sol.bin
1;
function v = opt(args, name, default)
  v = default;
  k = find(strcmp(args, name));
  if ~isempty(k)
    v = args{k + 1};
  end
end

args = argv();
n = str2double(opt(args, '--n', '10'));
rtol = str2double(opt(args, '--rtol', '1e-6'));
atol = str2double(opt(args, '--atol', '1e-9'));
out = opt(args, '--out', '');
maxord = str2double(opt(args, '--max-order', '5'));
% Octave 7 does not expose IDA's step limit (500 steps per output interval),
% so the output grid is SUB times finer than 1 ms and every SUB-th row kept
sub = str2double(opt(args, '--sub', '20'));

P0 = 5e6; T_RISE = 0.1; I = 5e5; R = 1e8; C = 1e-7 / 1.5e9;
AREA = 1e-4; M = 0.05; K = 1e7; D = 20; T_END = 0.2; DT = 1e-3;
s = 4 * n;
rows = []; cols = []; vals = [];
qi = @(i) 2 * i - 1; pi_ = @(i) 2 * i; xi = @(j) 2 * n + 2 * j - 1; vi = @(j) 2 * n + 2 * j;
for i = 1:n
  if i > 1
    rows(end+1) = qi(i); cols(end+1) = pi_(i-1); vals(end+1) = 1 / I;
  end
  rows(end+1) = qi(i); cols(end+1) = qi(i); vals(end+1) = -R / I;
  rows(end+1) = qi(i); cols(end+1) = pi_(i); vals(end+1) = -1 / I;
  rows(end+1) = pi_(i); cols(end+1) = qi(i); vals(end+1) = 1 / C;
  if i < n
    rows(end+1) = pi_(i); cols(end+1) = qi(i+1); vals(end+1) = -1 / C;
  else
    rows(end+1) = pi_(i); cols(end+1) = vi(1); vals(end+1) = -AREA / C;
  end
end
for j = 1:n
  rows(end+1) = xi(j); cols(end+1) = vi(j); vals(end+1) = 1;
  if j == 1
    rows(end+1) = vi(1); cols(end+1) = pi_(n); vals(end+1) = AREA / M;
    links = 1;
  else
    links = 2;
    rows(end+1) = vi(j); cols(end+1) = xi(j-1); vals(end+1) = K / M;
    rows(end+1) = vi(j); cols(end+1) = vi(j-1); vals(end+1) = D / M;
  end
  rows(end+1) = vi(j); cols(end+1) = xi(j); vals(end+1) = -links * K / M;
  rows(end+1) = vi(j); cols(end+1) = vi(j); vals(end+1) = -links * D / M;
  if j < n
    rows(end+1) = vi(j); cols(end+1) = xi(j+1); vals(end+1) = K / M;
    rows(end+1) = vi(j); cols(end+1) = vi(j+1); vals(end+1) = D / M;
  end
end
A = sparse(rows, cols, vals, s, s);
b = zeros(s, 1); b(1) = 1 / I;
nom = zeros(s, 1);
nom(1:2:2*n) = 1e-5; nom(2:2:2*n) = 1e5; nom(2*n+1:2:end) = 1; nom(2*n+2:2:end) = 1;
src = @(t) (t < T_RISE) * 0.5 * P0 * (1 - cos(pi * t / T_RISE)) + (t >= T_RISE) * P0;
f = @(t, y) A * y + b * src(t);
o = odeset('RelTol', rtol, 'AbsTol', atol * nom, 'Jacobian', A, 'MaxStep', T_END, 'MaxOrder', maxord);
tg = (0:round(sub * T_END / DT)) * DT / sub;
kr = round(sub * T_RISE / DT);
c0 = cputime(); tic;
[t1, y1] = ode15s(f, tg(1:kr+1), zeros(s, 1), o);
[t2, y2] = ode15s(f, tg(kr+1:end), y1(end, :)', o);
elapsed = toc; cpu = cputime() - c0;
sol = [y1; y2(2:end, :)];
sol = sol(1:sub:end, :);
if ~isempty(out)
  fid = fopen(out, 'w'); fwrite(fid, sol', 'double', 0, 'ieee-le'); fclose(fid);
end
[~, rss] = system(sprintf('grep VmHWM /proc/%d/status', getpid()));
rss_kib = sscanf(strrep(rss, 'VmHWM:', ''), '%f');
printf('{"tool": "octave", "method": "ode15s", "max_order": %d, "n": %d, "rtol": %g, "atol": %g, "time_s": %.6f, "cpu_s": %.6f, "rows": %d, "maxrss_kib": %g}\n', ...
       maxord, n, rtol, atol, elapsed, cpu, size(sol, 1), rss_kib);
