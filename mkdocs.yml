# The manual in docs/ as a site: `mkdocs build --strict` (the docs_site test) or
# `mkdocs serve` to read it at http://127.0.0.1:8000. Debian's mkdocs (scripts/setup.sh).
site_name: suspftc manual
site_description: Sensor fault-tolerant control of a full car's active suspension, as a simulation service
docs_dir: docs
site_dir: out/site
use_directory_urls: false
strict: true
theme:
  name: mkdocs
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts: concepts.md
  - Scenarios: scenarios.md
  - Programs:
      - suspd: suspd.md
      - susp: susp.md
      - suspsim: suspsim.md
      - suspd reference: reference/suspd.md
      - susp reference: reference/susp.md
      - suspsim reference: reference/suspsim.md
      - Web page: web.md
      - DDS topics: dds-topics.md
      - Other DDS vendors: interop.md
      - Install and package: install.md
  - Results:
      - Results: results.md
      - Paper claims: claims.md
      - Model reference: model-reference.md
      - Tyre and road holding: tyre.md
  - Data:
      - Recording: recording.md
      - Recordings: recordings.md
      - Formats: formats.md
  - Fault tolerance:
      - Model error and sensor noise: model-error.md
      - Robust fault detection: fdi-robust.md
      - Safe degraded mode: safe-mode.md
  - Campaigns:
      - Campaigns: campaigns.md
      - On a cluster: campaigns-cluster.md
  - Python API: python.md
  - Security: security.md
  - Robustness: robustness.md
  - Limits: limits.md
  - Performance: performance.md
  - Testing: testing.md
  - Test waits: test-waits.md
  - Architecture: architecture.md
  - Reports:
      - Paper report: paper/report.md
      - Detector benchmark: fdi/benchmark.md
      - Detector under model error: fdi/robustness.md
      - Actuator faults: actuator/table.md
      - Sensor-fault matrix: campaigns/sensor-faults/summary.md
      - Monte Carlo: campaigns/monte-carlo/summary.md
      - Parameter robustness: campaigns/parameter-robustness/summary.md
      - Detector false alarms: campaigns/fdi-false-alarms/summary.md
