#!/usr/bin/env bash
# Installs the system packages granflow-gpu needs: Mesa's Vulkan drivers, which include
# lavapipe, the software Vulkan adapter used where no GPU is present (Debian/Ubuntu).
set -euo pipefail
if ! ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1; then
    SUDO=""
    [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq mesa-vulkan-drivers >/dev/null
fi
