# Deployment (deploy/): the offline checks of what a cluster or a Docker engine would read, which
# need neither, and the scale-out behaviour for real on loopback (replicas sharing one store,
# nginx's scene-affine balancing in front of three of them, promtool on a scraped /metrics).
# deploy/install-deps.sh installs the tools (yamllint, nginx, docker-compose, prometheus, and the
# npm packages of deploy/check); kubectl with kustomize comes with this machine kind.
set(deploy_dir ${PROJECT_SOURCE_DIR}/deploy)

add_test(NAME deploy_yamllint
  COMMAND yamllint --strict -c ${deploy_dir}/.yamllint ${deploy_dir})
foreach(overlay IN ITEMS cpu gpu)
  add_test(NAME deploy_kustomize_${overlay}
    COMMAND kubectl kustomize ${deploy_dir}/k8s/overlays/${overlay})
endforeach()
set(k8s_dirs k8s/overlays/cpu k8s/overlays/gpu k8s/prometheus-adapter)
add_test(NAME deploy_k8s_schema
  COMMAND node check/k8s_check.mjs ${k8s_dirs}
  WORKING_DIRECTORY ${deploy_dir})
add_test(NAME deploy_k8s_schema_catches_mistakes
  COMMAND node check/k8s_check.mjs --self-test ${k8s_dirs}
  WORKING_DIRECTORY ${deploy_dir})
add_test(NAME deploy_nginx_config COMMAND bash ${deploy_dir}/check/nginx_check.sh)
add_test(NAME deploy_compose_config COMMAND bash ${deploy_dir}/check/compose_check.sh)
set_tests_properties(deploy_yamllint deploy_kustomize_cpu deploy_kustomize_gpu deploy_k8s_schema
  deploy_k8s_schema_catches_mistakes deploy_nginx_config deploy_compose_config
  PROPERTIES TIMEOUT 120)

sv_add_test(deploy_scale_out_test
  SOURCES replicas_test.cc balancer_test.cc metrics_test.cc
  DEPS sv_server_testing
  TIMEOUT 120)
target_compile_definitions(deploy_scale_out_test PRIVATE SV_DEPLOY_DIR="${deploy_dir}")
