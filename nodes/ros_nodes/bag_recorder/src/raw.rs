//! A rustdds reader adapter that keeps each sample's serialized bytes instead of decoding
//! them: what a recorder stores is what the publisher sent, for any type.

use rustdds::{
    RepresentationIdentifier,
    no_key::{Decode, DefaultDecoder, DeserializerAdapter},
};

/// One serialized sample: its representation (CDR little or big endian) and payload.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawSample {
    /// The 2-byte representation identifier.
    pub representation: [u8; 2],
    /// The payload after the 4-byte encapsulation header.
    pub payload: Vec<u8>,
}

impl RawSample {
    /// The sample as ROS 2 serializes it: the encapsulation header (representation, 2
    /// option bytes of 0), then the payload.
    pub fn to_cdr(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(4 + self.payload.len());
        out.extend_from_slice(&self.representation);
        out.extend_from_slice(&[0, 0]);
        out.extend_from_slice(&self.payload);
        out
    }
}

/// The adapter (`SimpleDataReader<RawSample, RawAdapter>`).
#[derive(Debug, Clone, Copy, Default)]
pub struct RawAdapter;

/// Its decoder: copies the bytes.
#[derive(Debug, Clone, Copy, Default)]
pub struct RawDecoder;

impl DeserializerAdapter<RawSample> for RawAdapter {
    type Error = std::convert::Infallible;
    type Decoded = RawSample;

    fn supported_encodings() -> &'static [RepresentationIdentifier] {
        &[
            RepresentationIdentifier::CDR_LE,
            RepresentationIdentifier::CDR_BE,
        ]
    }

    fn transform_decoded(decoded: RawSample) -> RawSample {
        decoded
    }
}

impl DefaultDecoder<RawSample> for RawAdapter {
    type Decoder = RawDecoder;
    const DECODER: RawDecoder = RawDecoder;
}

impl<'de> Decode<'de, RawSample> for RawDecoder {
    type Error = std::convert::Infallible;

    fn decode_bytes(
        self,
        input_bytes: &'de [u8],
        encoding: RepresentationIdentifier,
    ) -> Result<RawSample, Self::Error> {
        Ok(RawSample {
            representation: encoding.to_bytes(),
            payload: input_bytes.to_vec(),
        })
    }
}
