"""Reflection for every client: Python's grpcio-reflection speaks v1alpha. A client built from
the reflection service alone lists the services, finds the API's messages and is refused a
bad spec with INVALID_ARGUMENT naming the field."""

from __future__ import annotations

import grpc
from google.protobuf import descriptor_pool, message_factory
from grpc_reflection.v1alpha.proto_reflection_descriptor_database import ProtoReflectionDescriptorDatabase

from conftest import Cluster


def test_v1alpha_reflection_lists_and_describes_the_api(cluster: Cluster) -> None:
    channel = grpc.insecure_channel(cluster.address.removeprefix("http://"))
    database = ProtoReflectionDescriptorDatabase(channel)
    services = set(database.get_services())
    assert {"mfprc.v1.Coordinator", "mfprc.v1.WorkerHub", "grpc.health.v1.Health"} <= services

    pool = descriptor_pool.DescriptorPool(database)
    coordinator = pool.FindServiceByName("mfprc.v1.Coordinator")
    submit = coordinator.FindMethodByName("SubmitRun")
    request_class = message_factory.GetMessageClass(submit.input_type)
    response_class = message_factory.GetMessageClass(submit.output_type)
    call = channel.unary_unary(
        "/mfprc.v1.Coordinator/SubmitRun",
        request_serializer=request_class.SerializeToString,
        response_deserializer=response_class.FromString,
    )
    bad = "[evolution]\npopulation_size = 0\n[evaluation]\nkind = \"test_problem\"\nproblem = \"zdt1\"\n"
    try:
        call(request_class(spec_toml=bad), timeout=10)
    except grpc.RpcError as e:
        assert e.code() == grpc.StatusCode.INVALID_ARGUMENT
        assert "evolution.population_size" in e.details()
    else:
        raise AssertionError("a bad spec was accepted")
    # A good one is taken.
    good = bad.replace("population_size = 0", "population_size = 4")
    answer = call(request_class(spec_toml=good, request_id="reflection"), timeout=10)
    assert answer.run.run_id > 0
    channel.close()
