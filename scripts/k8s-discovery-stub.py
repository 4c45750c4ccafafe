"""A stand-in for a Kubernetes API server's discovery endpoints, for `kubectl create
--dry-run=client` without a cluster (scripts/k8s-check): kubectl asks which API groups and kinds
exist before it builds objects from manifests. Answers /api, /apis, /api/v1 and /apis/batch/v1
with the kinds deploy/k8s uses; everything else is 404. Usage: k8s-discovery-stub.py PORT"""
import json
import sys
from http.server import BaseHTTPRequestHandler, HTTPServer


def resources(group_version, kinds):
    return {
        "kind": "APIResourceList",
        "apiVersion": "v1",
        "groupVersion": group_version,
        "resources": [
            {"name": plural, "singularName": kind.lower(), "namespaced": True, "kind": kind,
             "verbs": ["create", "get", "list", "delete"]}
            for plural, kind in kinds
        ],
    }


DOCUMENTS = {
    "/api": {"kind": "APIVersions", "versions": ["v1"], "serverAddressByClientCIDRs": []},
    "/apis": {
        "kind": "APIGroupList",
        "apiVersion": "v1",
        "groups": [{
            "name": "batch",
            "versions": [{"groupVersion": "batch/v1", "version": "v1"}],
            "preferredVersion": {"groupVersion": "batch/v1", "version": "v1"},
        }],
    },
    "/api/v1": resources("v1", [("persistentvolumeclaims", "PersistentVolumeClaim"),
                                ("configmaps", "ConfigMap")]),
    "/apis/batch/v1": resources("batch/v1", [("jobs", "Job")]),
}


class Discovery(BaseHTTPRequestHandler):
    def do_GET(self):
        document = DOCUMENTS.get(self.path.split("?")[0])
        if document is None:
            self.send_response(404)
            self.end_headers()
            return
        body = json.dumps(document).encode()
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, *args):
        pass


HTTPServer(("127.0.0.1", int(sys.argv[1])), Discovery).serve_forever()
