import pytest
from report_sample import assessment as sample_assessment


@pytest.fixture
def assessment() -> dict:
    return sample_assessment()
