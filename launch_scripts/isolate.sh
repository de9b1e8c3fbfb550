# Sourced by the demo and benchmark scripts. `isolated CMD...` runs CMD in a private network
# namespace with only loopback (as root, or with unprivileged user namespaces), so DDS cannot
# reach any other host; where neither is allowed it falls back to LOCALHOST discovery.
isolated() {
    export ROS_AUTOMATIC_DISCOVERY_RANGE=${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}
    local flags
    for flags in "--net" "--map-root-user --net"; do
        # shellcheck disable=SC2086
        if unshare $flags -- true 2>/dev/null; then
            # shellcheck disable=SC2086
            unshare $flags -- bash -c 'ip link set lo up && exec "$@"' isolated "$@"
            return
        fi
    done
    echo "note: no network namespace available here; using LOCALHOST discovery" >&2
    "$@"
}
