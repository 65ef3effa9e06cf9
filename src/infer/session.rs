//! One ONNX model in an ONNX Runtime session: loading on a device, its declared tensors, and a
//! float-in, floats-out run.

use super::{guarded, init_runtime, Device, InferError, RuntimeInfo, SessionConfig};
use ort::execution_providers::{CUDAExecutionProvider, ExecutionProvider};
use ort::session::Session;
use ort::value::{Tensor, ValueType};
use std::path::{Path, PathBuf};

/// A declared input or output: name, element type and dimensions (−1 where dynamic).
#[derive(Debug, Clone, PartialEq)]
pub struct TensorInfo {
    /// Tensor name.
    pub name: String,
    /// `float32`, `int64`, ... or `not a tensor`.
    pub element_type: String,
    /// Dimensions, −1 for a dynamic one.
    pub dims: Vec<i64>,
}

/// A float tensor returned by [`Model::run`].
#[derive(Debug, Clone, PartialEq)]
pub struct OutputTensor {
    /// Dimensions.
    pub dims: Vec<i64>,
    /// Row-major values.
    pub data: Vec<f32>,
}

/// Values of one named model input, in the element type the model declares.
#[derive(Debug, Clone, PartialEq)]
pub enum InputValues {
    /// float32 values.
    F32(Vec<f32>),
    /// int64 values.
    I64(Vec<i64>),
    /// int32 values.
    I32(Vec<i32>),
}

/// One named input of [`Model::run_inputs`]: dimensions and row-major values.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedInput {
    /// The model's input name.
    pub name: String,
    /// Dimensions.
    pub dims: Vec<usize>,
    /// Row-major values.
    pub values: InputValues,
}

/// A loaded model.
pub struct Model {
    session: Session,
    path: PathBuf,
    inputs: Vec<TensorInfo>,
    outputs: Vec<TensorInfo>,
    runtime: RuntimeInfo,
    device: Device,
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("path", &self.path)
            .field("inputs", &self.inputs)
            .field("outputs", &self.outputs)
            .field("device", &self.device)
            .finish()
    }
}

fn tensor_info(name: &str, ty: &ValueType) -> TensorInfo {
    match ty {
        ValueType::Tensor { ty, shape, .. } => TensorInfo {
            name: name.to_string(),
            element_type: ty.to_string(),
            dims: shape.iter().copied().collect(),
        },
        other => TensorInfo {
            name: name.to_string(),
            element_type: format!("not a tensor ({other:?})"),
            dims: Vec::new(),
        },
    }
}

impl Model {
    /// Loads `path` on `config.device`, starting the runtime when needed.
    ///
    /// ```no_run
    /// use atoll::infer::{Model, SessionConfig};
    /// let model = Model::load("tests/models/segment_green.onnx".as_ref(), &SessionConfig::default()).unwrap();
    /// assert_eq!(model.inputs()[0].dims.len(), 4);
    /// ```
    pub fn load(path: &Path, config: &SessionConfig) -> Result<Model, InferError> {
        let runtime = init_runtime()?;
        if !path.is_file() {
            return Err(InferError::ModelLoad {
                path: path.to_path_buf(),
                reason: "no such file".to_string(),
            });
        }
        let load_err = |reason: String| InferError::ModelLoad {
            path: path.to_path_buf(),
            reason,
        };
        let built = guarded(|| -> Result<Session, InferError> {
            let mut builder = Session::builder().map_err(|e| load_err(e.to_string()))?;
            if let Some(n) = config.threads {
                builder = builder
                    .with_intra_threads(n)
                    .map_err(|e| load_err(e.to_string()))?;
            }
            if config.device == Device::Cuda {
                let no_cuda = |reason: String| InferError::NoCuda {
                    path: runtime.path.clone(),
                    reason,
                };
                let cuda = CUDAExecutionProvider::default();
                match cuda.is_available() {
                    Ok(true) => {}
                    Ok(false) => {
                        return Err(no_cuda(
                            "the library was built without CUDAExecutionProvider".to_string(),
                        ))
                    }
                    Err(e) => return Err(no_cuda(e.to_string())),
                }
                builder = builder
                    .with_execution_providers([cuda.build().error_on_failure()])
                    .map_err(|e| no_cuda(e.to_string()))?;
            }
            builder
                .commit_from_file(path)
                .map_err(|e| load_err(e.to_string()))
        });
        let session = built.map_err(load_err)??;
        let inputs = session
            .inputs
            .iter()
            .map(|i| tensor_info(&i.name, &i.input_type))
            .collect();
        let outputs = session
            .outputs
            .iter()
            .map(|o| tensor_info(&o.name, &o.output_type))
            .collect();
        Ok(Model {
            session,
            path: path.to_path_buf(),
            inputs,
            outputs,
            runtime,
            device: config.device,
        })
    }

    /// The model file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Declared inputs.
    pub fn inputs(&self) -> &[TensorInfo] {
        &self.inputs
    }

    /// Declared outputs.
    pub fn outputs(&self) -> &[TensorInfo] {
        &self.outputs
    }

    /// The runtime that runs it.
    pub fn runtime(&self) -> &RuntimeInfo {
        &self.runtime
    }

    /// The device it runs on.
    pub fn device(&self) -> Device {
        self.device
    }

    /// An error about this model's signature.
    pub fn signature_error(&self, problem: String) -> InferError {
        InferError::Signature {
            path: self.path.clone(),
            problem,
        }
    }

    /// Runs the model on several named inputs of mixed element types and returns the float
    /// outputs named in `wanted`, in that order.
    pub fn run_inputs(
        &mut self,
        inputs: Vec<NamedInput>,
        wanted: &[&str],
    ) -> Result<Vec<OutputTensor>, InferError> {
        let path = self.path.clone();
        let run_err = |reason: String| InferError::Run {
            path: path.clone(),
            reason,
        };
        let session = &mut self.session;
        let result = guarded(|| -> Result<Vec<OutputTensor>, InferError> {
            let mut feed: Vec<(String, ort::value::DynValue)> = Vec::with_capacity(inputs.len());
            for input in inputs {
                let dims = input.dims;
                let value = match input.values {
                    InputValues::F32(v) => Tensor::from_array((dims, v)).map(|t| t.into_dyn()),
                    InputValues::I64(v) => Tensor::from_array((dims, v)).map(|t| t.into_dyn()),
                    InputValues::I32(v) => Tensor::from_array((dims, v)).map(|t| t.into_dyn()),
                }
                .map_err(|e| run_err(format!("input {:?}: {e}", input.name)))?;
                feed.push((input.name, value));
            }
            let outputs = session.run(feed).map_err(|e| run_err(e.to_string()))?;
            wanted
                .iter()
                .map(|name| {
                    let value = outputs
                        .get(*name)
                        .ok_or_else(|| run_err(format!("no output named {name:?}")))?;
                    let (shape, values) = value
                        .try_extract_tensor::<f32>()
                        .map_err(|e| run_err(format!("output {name:?}: {e}")))?;
                    Ok(OutputTensor {
                        dims: shape.iter().copied().collect(),
                        data: values.to_vec(),
                    })
                })
                .collect()
        });
        result.map_err(run_err)?
    }

    /// Runs the model on one float input of shape `dims` (row-major `data`) and returns the
    /// float outputs named in `wanted`, in that order.
    pub fn run(
        &mut self,
        input: &str,
        dims: &[usize],
        data: Vec<f32>,
        wanted: &[&str],
    ) -> Result<Vec<OutputTensor>, InferError> {
        let one = NamedInput {
            name: input.to_string(),
            dims: dims.to_vec(),
            values: InputValues::F32(data),
        };
        self.run_inputs(vec![one], wanted)
    }
}
