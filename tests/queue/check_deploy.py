#!/usr/bin/env python3
"""Checks deploy/ against the build: the Dockerfile's package lists against
deploy/install-deps.sh and against what the built binaries link, and the
compose file and Kubernetes manifests for parse errors, unknown server flags
and the properties the deployment relies on. Prints every problem; exit 1 if
there is any. Run by tests/queue/deploy_test.cpp."""
import argparse
import os
import re
import shlex
import subprocess
import sys

import yaml

problems = []


def problem(msg):
    problems.append(msg)


def sh_array(text, name):
    m = re.search(r'^%s=\((.*?)\)' % name, text, re.S | re.M)
    if not m:
        problem('install-deps.sh: no %s=(...) array' % name)
        return []
    body = '\n'.join(l.split('#', 1)[0] for l in m.group(1).splitlines())
    return body.split()


_owner_cache = {}


def dpkg_packages_of(paths):
    """Owning package per path, with one dpkg -S call for all of them."""
    todo = set()
    for p in paths:
        real = os.path.realpath(p)
        alt = real[4:] if real.startswith('/usr/') else '/usr' + real
        todo |= {p, real, alt}
    todo -= set(_owner_cache)
    if todo:
        out = subprocess.run(['dpkg', '-S'] + sorted(todo), capture_output=True, text=True).stdout
        for line in out.splitlines():
            pkg, _, path = line.partition(': ')
            _owner_cache[path.strip()] = pkg.split(':')[0].strip()
    result = set()
    for p in paths:
        real = os.path.realpath(p)
        alt = real[4:] if real.startswith('/usr/') else '/usr' + real
        owner = _owner_cache.get(p) or _owner_cache.get(real) or _owner_cache.get(alt)
        if owner:
            result.add(owner)
        else:
            problem('no Debian package owns %s' % p)
    return result


def depends_closure(packages):
    """Installed packages reachable through Depends/Pre-Depends."""
    out = subprocess.run(['dpkg-query', '-W', '-f=${Package}\t${Depends}, ${Pre-Depends}\n'],
                         capture_output=True, text=True).stdout
    deps = {}
    for line in out.splitlines():
        name, _, rest = line.partition('\t')
        names = []
        for alt in rest.split(','):
            for choice in alt.split('|'):
                n = choice.strip().split(' ')[0].split(':')[0]
                if n:
                    names.append(n)
        deps[name] = names
    seen, todo = set(), list(packages)
    while todo:
        p = todo.pop()
        if p in seen:
            continue
        seen.add(p)
        todo.extend(deps.get(p, []))
    return seen


def linked_libraries(binary):
    """(direct NEEDED sonames resolved to paths, every path ldd resolves)."""
    ldd = subprocess.run(['ldd', binary], capture_output=True, text=True, check=True).stdout
    paths = {}
    for line in ldd.splitlines():
        m = re.match(r'\s*(\S+) => (\S+)', line)
        if m and m.group(2) != 'not':
            paths[m.group(1)] = m.group(2)
        elif 'not found' in line:
            problem('%s: %s' % (binary, line.strip()))
    elf = subprocess.run(['readelf', '-d', binary], capture_output=True, text=True, check=True).stdout
    needed = re.findall(r'\(NEEDED\)\s+Shared library: \[(.+?)\]', elf)
    direct = [paths[n] for n in needed if n in paths]
    return direct, list(paths.values())


def check_dockerfile(repo, binaries, build_packages):
    text = open(os.path.join(repo, 'deploy/Dockerfile')).read()
    stages = re.split(r'^FROM ', text, flags=re.M)[1:]
    if len(stages) < 2:
        problem('Dockerfile: expected a build and a runtime stage')
        return
    build, runtime = stages[0], stages[-1]
    if not build.startswith('debian:bookworm '):
        problem('Dockerfile: the build stage must be FROM debian:bookworm')
    if 'install-deps.sh' not in build:
        problem('Dockerfile: the build stage must install its packages with deploy/install-deps.sh')
    if re.search(r'apt-get install', build):
        problem('Dockerfile: the build stage installs packages besides install-deps.sh')
    if not runtime.startswith('debian:bookworm-slim'):
        problem('Dockerfile: the runtime stage must be FROM debian:bookworm-slim')
    user = re.search(r'^USER\s+(\S+)', runtime, re.M)
    if not user or user.group(1).split(':')[0] in ('0', 'root'):
        problem('Dockerfile: the runtime stage must switch to a non-root USER')
    if not re.search(r'^HEALTHCHECK\s', runtime, re.M):
        problem('Dockerfile: the runtime stage has no HEALTHCHECK')
    m = re.search(r'^ARG RUNTIME_PACKAGES="([^"]*)"', runtime, re.M)
    if not m:
        problem('Dockerfile: no ARG RUNTIME_PACKAGES="..." in the runtime stage')
        return
    runtime_packages = set(m.group(1).split())
    blas = re.search(r'^ARG BLAS_PACKAGES="([^"]*)"', runtime, re.M)
    blas_packages = set(blas.group(1).split()) if blas else set()
    for p in sorted(blas_packages - set(build_packages)):
        problem('Dockerfile BLAS_PACKAGES has %s, which install-deps.sh does not install' % p)
    for b in binaries:
        if os.path.basename(b) not in runtime:
            problem('Dockerfile: the runtime stage does not copy %s' % os.path.basename(b))

    # In every Debian image already (libc6 and the C++ runtime apt needs).
    base = {'libc6', 'libgcc-s1', 'libstdc++6'}
    direct, every = set(), set()
    for b in binaries:
        d, e = linked_libraries(b)
        direct |= dpkg_packages_of(d)
        every |= dpkg_packages_of(e)
    wanted = direct - base
    for p in sorted(wanted - runtime_packages):
        problem('Dockerfile RUNTIME_PACKAGES lacks %s (a library the binaries link directly)' % p)
    for p in sorted(runtime_packages - wanted):
        problem('Dockerfile RUNTIME_PACKAGES has %s, which no binary links directly' % p)
    closure = depends_closure(runtime_packages | blas_packages | base)
    for p in sorted(every - closure):
        problem('%s is linked (indirectly) but not pulled in by RUNTIME_PACKAGES' % p)
    # The runtime libraries are the ones the build stage's -dev packages
    # brought (so their versions are the ones the binaries were built with).
    build_closure = depends_closure(build_packages)
    for p in sorted(runtime_packages - build_closure):
        problem('RUNTIME_PACKAGES has %s, which no BUILD_PACKAGES entry of install-deps.sh depends on' % p)


def server_flags(server):
    out = subprocess.run([server, '--help'], capture_output=True, text=True).stdout
    return set(re.findall(r'^\s+--([a-z0-9-]+)', out, re.M))


def flags_in(args):
    names = []
    for a in args:
        if isinstance(a, str) and a.startswith('--'):
            names.append(a[2:].split('=', 1)[0])
    return names


def flag_value(args, name):
    for i, a in enumerate(args):
        if a == '--' + name and i + 1 < len(args):
            return args[i + 1]
        if a.startswith('--' + name + '='):
            return a.split('=', 1)[1]
    return None


def check_compose(repo, known):
    path = os.path.join(repo, 'deploy/docker-compose.yml')
    doc = yaml.safe_load(open(path))
    svc = doc.get('services', {})
    for name in ('redis', 'api', 'worker'):
        if name not in svc:
            problem('docker-compose.yml: no service %s' % name)
    if problems:
        return
    if 'redis.conf' not in ' '.join(svc['redis'].get('command', [])):
        problem('docker-compose.yml: redis does not run with deploy/redis.conf')
    for name, role in (('api', 'api'), ('worker', 'worker')):
        s = svc[name]
        args = s.get('command', [])
        if s.get('deploy', {}).get('replicas') != 2:
            problem('docker-compose.yml: %s wants 2 replicas' % name)
        if flag_value(args, 'role') != role:
            problem('docker-compose.yml: %s runs without --role %s' % (name, role))
        if not (flag_value(args, 'queue') or '').startswith('redis://redis:'):
            problem('docker-compose.yml: %s does not use the redis service as --queue' % name)
        for f in flags_in(args):
            if f not in known:
                problem('docker-compose.yml: %s uses --%s, which wavequad-server does not know' % (name, f))
    grace = int(flag_value(svc['worker']['command'], 'shutdown-grace') or 0)
    stop = svc['worker'].get('stop_grace_period', '10s')
    if int(stop.rstrip('s')) <= grace:
        problem('docker-compose.yml: worker stop_grace_period %s does not cover --shutdown-grace %d' % (stop, grace))


def check_k8s(repo, known, stream, group):
    kdir = os.path.join(repo, 'deploy/k8s')
    docs = []
    for f in sorted(os.listdir(kdir)):
        if f.endswith('.yaml'):
            for d in yaml.safe_load_all(open(os.path.join(kdir, f))):
                if d:
                    docs.append((f, d))
    by = {}
    for f, d in docs:
        for key in ('apiVersion', 'kind'):
            if key not in d:
                problem('%s: a document without %s' % (f, key))
        if d.get('kind') == 'Kustomization':
            for r in d.get('resources', []):
                if not os.path.exists(os.path.join(kdir, r)):
                    problem('kustomization.yaml lists a missing %s' % r)
            continue
        by[(d.get('kind'), d.get('metadata', {}).get('name'))] = d
    for key in [('Deployment', 'wavequad-api'), ('Deployment', 'wavequad-worker'),
                ('Service', 'wavequad-api'), ('PodDisruptionBudget', 'wavequad-api'),
                ('PodDisruptionBudget', 'wavequad-worker'), ('ScaledObject', 'wavequad-worker'),
                ('ConfigMap', 'wavequad-redis')]:
        if key not in by:
            problem('k8s: no %s %s' % key)
    if problems:
        return
    if by[('Service', 'wavequad-api')]['spec'].get('clusterIP') != 'None':
        problem('k8s: the api Service must be headless (clusterIP: None) for client-side balancing')
    for name, role in (('wavequad-api', 'api'), ('wavequad-worker', 'worker')):
        dep = by[('Deployment', name)]
        pod = dep['spec']['template']['spec']
        labels = dep['spec']['template']['metadata']['labels']
        if dep['spec']['selector']['matchLabels'].items() - labels.items():
            problem('k8s: %s selector does not match its pod labels' % name)
        for c in pod['containers']:
            args = c.get('args', [])
            if flag_value(args, 'role') != role:
                problem('k8s: %s runs without --role %s' % (name, role))
            for f in flags_in(args):
                if f not in known:
                    problem('k8s: %s uses --%s, which wavequad-server does not know' % (name, f))
            for probe in ('livenessProbe', 'readinessProbe'):
                if 'grpc' not in c.get(probe, {}):
                    problem('k8s: %s has no gRPC %s' % (name, probe))
            res = c.get('resources', {})
            for k in ('requests', 'limits'):
                if not {'cpu', 'memory'} <= set(res.get(k, {})):
                    problem('k8s: %s lacks cpu/memory %s' % (name, k))
            if role == 'worker':
                grace = int(flag_value(args, 'shutdown-grace') or 0)
                timeout = int(flag_value(args, 'job-timeout') or 0)
                tgps = pod.get('terminationGracePeriodSeconds', 30)
                if tgps <= grace or grace < timeout:
                    problem('k8s: worker terminationGracePeriodSeconds %d must exceed --shutdown-grace %d, '
                            'which must cover --job-timeout %d' % (tgps, grace, timeout))
    so = by[('ScaledObject', 'wavequad-worker')]
    if so['spec']['scaleTargetRef']['name'] != 'wavequad-worker':
        problem('k8s: the ScaledObject does not scale the worker Deployment')
    lag = [t for t in so['spec']['triggers'] if t['type'] == 'redis-streams' and 'lagCount' in t['metadata']]
    if not lag:
        problem('k8s: no redis-streams trigger on lagCount')
    for t in so['spec']['triggers']:
        md = t['metadata']
        if md.get('stream') != stream or md.get('consumerGroup') != group:
            problem('k8s: KEDA trigger watches %s/%s, the server uses %s/%s'
                    % (md.get('stream'), md.get('consumerGroup'), stream, group))
    conf = by[('ConfigMap', 'wavequad-redis')]['data']['redis.conf']
    if conf.strip() != open(os.path.join(repo, 'deploy/redis.conf')).read().strip():
        problem('k8s/redis.yaml: its redis.conf differs from deploy/redis.conf')


def check_redis_conf(repo):
    conf = open(os.path.join(repo, 'deploy/redis.conf')).read()
    settings = {}
    for line in conf.splitlines():
        line = line.split('#', 1)[0].strip()
        if line:
            k, _, v = line.partition(' ')
            settings[k] = v.strip()
    if settings.get('appendonly') != 'yes':
        problem('redis.conf: appendonly must be yes')
    if settings.get('maxmemory-policy') != 'noeviction':
        problem('redis.conf: maxmemory-policy must be noeviction (eviction drops queued jobs)')


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--repo', required=True)
    ap.add_argument('--server', required=True)
    ap.add_argument('--client', required=True)
    ap.add_argument('--stream', required=True)
    ap.add_argument('--group', required=True)
    a = ap.parse_args()
    deps = open(os.path.join(a.repo, 'deploy/install-deps.sh')).read()
    build_packages = sh_array(deps, 'BUILD_PACKAGES')
    sh_array(deps, 'TEST_PACKAGES')
    check_dockerfile(a.repo, [a.server, a.client], build_packages)
    known = server_flags(a.server)
    if 'queue' not in known:
        problem('wavequad-server --help lists no --queue')
    check_compose(a.repo, known)
    check_k8s(a.repo, known, a.stream, a.group)
    check_redis_conf(a.repo)
    for p in problems:
        print('deploy: ' + p)
    print('deploy: %d problem(s)' % len(problems))
    return 1 if problems else 0


if __name__ == '__main__':
    sys.exit(main())
